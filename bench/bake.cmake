slf_add_bench(bake SOURCES bench_bake.cpp DEPS slf::bake)
