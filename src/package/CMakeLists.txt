# Whole scenes: the .slfscene package (manifest + one .slfc per object) and the precompute job.
slf_add_module(package
  SOURCES scene_package.cpp
  DEPS slf::bake slf::generate slf::compress slf::material slf::slf nlohmann_json::nlohmann_json)
