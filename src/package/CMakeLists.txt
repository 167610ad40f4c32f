# Whole scenes: the precompute job writing .slfscene packages (the format: src/package_format), and
# scene import (glTF through tinygltf, the other formats through Assimp) into scene JSON + OBJs.
find_package(TinyGLTF REQUIRED CONFIG)
# Assimp through pkg-config (-lassimp only), not its CMake package: that one links libdraco
# directly, and libdraco.so.7 exports its own build of tinygltf, which then comes before
# libtinygltf in the symbol search order and breaks every glTF load ("one or more FS callback
# not set"). As a dependency of libassimp only, libdraco is searched after libtinygltf.
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
slf_add_module(package
  SOURCES scene_package.cpp mesh_output.cpp importer.cpp import_assimp.cpp gltf_writer.cpp gltf_export.cpp lightmap.cpp interior.cpp
  DEPS slf::package_format slf::bake slf::denoise slf::generate slf::compress slf::material slf::slf slf::atlas nlohmann_json::nlohmann_json)
target_link_libraries(slf_package PRIVATE TinyGLTF::TinyGLTF PkgConfig::ASSIMP)
