# The `slf view` window (GLFW + Dear ImGui with its glfw/opengl3 backends from libimgui-dev),
# linked into the slf command: one .slfc on its mesh (viewer.cpp) or a scene package
# (package_viewer.cpp). Skipped, like render, until render can be built.
if(NOT TARGET slf::render)
  return()
endif()
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
add_library(slf_viewer STATIC viewer.cpp viewer_ui.cpp package_viewer.cpp)
target_include_directories(slf_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE /usr/include/imgui/backends)
target_link_libraries(slf_viewer PUBLIC slf::render PRIVATE PkgConfig::IMGUI glfw)
target_link_libraries(slf PRIVATE slf_viewer)
target_compile_definitions(slf PRIVATE SLF_HAVE_RENDER=1)
