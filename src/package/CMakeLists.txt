# Whole scenes: the .slfscene package (manifest + one .slfc per object), the precompute job, and
# scene import (glTF through tinygltf, the other formats through Assimp) into scene JSON + OBJs.
find_package(TinyGLTF REQUIRED CONFIG)
find_package(assimp CONFIG REQUIRED)
slf_add_module(package
  SOURCES scene_package.cpp importer.cpp import_assimp.cpp
  DEPS slf::bake slf::generate slf::compress slf::material slf::slf slf::atlas nlohmann_json::nlohmann_json)
target_link_libraries(slf_package PRIVATE TinyGLTF::TinyGLTF assimp::assimp)
