find_package(tinyobjloader REQUIRED CONFIG GLOBAL)
find_package(TinyGLTF REQUIRED CONFIG GLOBAL)
slf_add_module(scene
  SOURCES mesh.cpp mirror_plane.cpp gltf_reader.cpp atlas.cpp scene.cpp builtin.cpp texture.cpp albedo_atlas.cpp
  DEPS slf::core slf::directions nlohmann_json::nlohmann_json
       tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
