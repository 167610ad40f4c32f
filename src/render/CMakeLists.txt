# render: GL contexts (EGL headless, GLFW), embedded GLSL, SLF and diffuse materials, HDR
# targets, tone mapping, CPU reference renderer. Needs compress (the .slfc it draws) and scene
# (meshes); until those modules exist the module is skipped.
if(NOT TARGET slf::compress OR NOT TARGET slf::scene)
  message(STATUS "render: skipped (needs the compress and scene modules)")
  return()
endif()
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_package(glfw3 3.3 REQUIRED CONFIG)

file(GLOB SLF_SHADER_FILES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag
  ${PROJECT_SOURCE_DIR}/shaders/*.comp ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
set(SLF_SHADERS_CPP ${CMAKE_CURRENT_BINARY_DIR}/shaders_embedded.cpp)
add_custom_command(OUTPUT ${SLF_SHADERS_CPP}
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders -DOUT=${SLF_SHADERS_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${SLF_SHADER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding GLSL shaders" VERBATIM)

slf_add_module(render
  SOURCES gl_context.cpp gl_util.cpp framebuffer.cpp tonemap.cpp tonemap_pass.cpp camera.cpp
          gpu_mesh.cpp face_culling.cpp frame_timer.cpp slf_material.cpp texel_tiles.cpp texel_geometry.cpp render_settings.cpp reference_renderer.cpp offscreen_renderer.cpp planar_mirror.cpp
          background.cpp package_camera.cpp package_scene.cpp
          ${SLF_SHADERS_CPP}
  DEPS slf::package_format slf::compress slf::scene slf::slf slf::core PkgConfig::EPOXY glfw)
