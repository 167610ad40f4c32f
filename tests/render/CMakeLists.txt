if(NOT TARGET slf::render)
  return()
endif()
slf_add_test(render SOURCES test_tonemap.cpp test_gl.cpp test_render.cpp test_planar_mirror.cpp test_scene_frame.cpp test_cli_render.cpp
  test_view_package.cpp test_culling.cpp test_view_reload.cpp test_rgtc_gl.cpp
  DEPS slf::render LABELS gl)
add_dependencies(test_render slf)
