# One file per subcommand (cmd_*.cpp); the table of subcommands is in commands.cpp.
file(GLOB SLF_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(slf main.cpp commands.cpp version.cpp ${SLF_COMMAND_SOURCES})
target_compile_definitions(slf PRIVATE SLF_VERSION="${PROJECT_VERSION}")
# Every module library but the OpenSceneGraph kit (a shared library for OSG's programs and plugins).
foreach(module IN LISTS SLF_BUILT_MODULES)
  if(NOT module STREQUAL "osg")
    target_link_libraries(slf PRIVATE slf::${module})
  endif()
endforeach()
target_link_libraries(slf PRIVATE CLI11::CLI11)
set_target_properties(slf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
