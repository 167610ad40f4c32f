# Benchmarks: one executable per stage; scripts/bench.sh runs each and they write JSON under
# build/bench/. slf_add_bench(<name> SOURCES ... DEPS ...)
function(slf_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(bench_${name} ${B_SOURCES})
  target_link_libraries(bench_${name} PRIVATE slf_options ${B_DEPS})
  target_include_directories(bench_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench-bin)
endfunction()

file(GLOB SLF_BENCH_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f IN LISTS SLF_BENCH_FILES)
  include(${f})
endforeach()
