# The `slf view` window (GLFW + Dear ImGui with its glfw/opengl3 backends from libimgui-dev),
# linked into the slf command. Skipped, like render, until render can be built. Scene packages
# (package_viewer.cpp) need the package module.
if(NOT TARGET slf::render)
  return()
endif()
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
add_library(slf_viewer STATIC viewer.cpp viewer_ui.cpp)
target_include_directories(slf_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE /usr/include/imgui/backends)
target_link_libraries(slf_viewer PUBLIC slf::render PRIVATE PkgConfig::IMGUI glfw)
if(TARGET slf::package)
  target_sources(slf_viewer PRIVATE package_viewer.cpp)
  target_link_libraries(slf_viewer PRIVATE slf::package)
else()
  target_sources(slf_viewer PRIVATE package_viewer_missing.cpp)
endif()
target_link_libraries(slf PRIVATE slf_viewer)
target_compile_definitions(slf PRIVATE SLF_HAVE_RENDER=1)
