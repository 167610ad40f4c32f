# The glTF export (slf/package/gltf_export.h): lightmap projections, the written asset re-read
# with tinygltf and Assimp, and the Khronos glTF-Validator (validate.mjs, node) on it.
find_package(TinyGLTF REQUIRED CONFIG)
pkg_check_modules(GLTF_TEST_ASSIMP REQUIRED IMPORTED_TARGET assimp)
slf_add_test(gltf SOURCES test_gltf_export.cpp DEPS slf::package)
# tinygltf before Assimp (src/package/CMakeLists.txt: libdraco exports its own tinygltf).
target_link_libraries(test_gltf PRIVATE TinyGLTF::TinyGLTF PkgConfig::GLTF_TEST_ASSIMP)
