# One GoogleTest executable per module (tests/<module>/), plus tests/apps for the command line.
# slf_add_test(<name> SOURCES ... DEPS ... [LABELS ...])
add_library(slf_test_util INTERFACE)
target_include_directories(slf_test_util INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(slf_test_util INTERFACE
  SLF_BINARY="$<TARGET_FILE:slf>" SLF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(slf_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(test_${name} ${T_SOURCES})
  target_link_libraries(test_${name} PRIVATE slf_options slf_test_util GTest::gtest GTest::gtest_main ${T_DEPS})
  gtest_discover_tests(test_${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES LABELS "${name};${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir IN LISTS SLF_BUILT_MODULES ITEMS apps fuzz gltf)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
