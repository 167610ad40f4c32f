# The .slfscene package format on its own (include/slf/package_format/manifest.h): what `slf render`,
# the viewers and the OpenSceneGraph kit read, without the precompute job (src/package).
slf_add_module(package_format
  SOURCES manifest.cpp
  DEPS slf::scene slf::slf slf::core nlohmann_json::nlohmann_json)
