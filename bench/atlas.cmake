slf_add_bench(atlas SOURCES bench_atlas.cpp DEPS slf::atlas slf::slf)
