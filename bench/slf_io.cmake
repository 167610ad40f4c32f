slf_add_bench(slf_io SOURCES slf_io.cpp DEPS slf::slf)
target_compile_definitions(bench_slf_io PRIVATE SLF_BINARY="$<TARGET_FILE:slf>")
add_dependencies(bench_slf_io slf)
