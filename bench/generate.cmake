# Outgoing-SLF generation on cushion-box's incoming SLF: naive vs spherical harmonics vs wavelets
# (speed-up, error). The material swap is bench/swap.cmake.
slf_add_bench(generate SOURCES generate.cpp DEPS slf::generate slf::bake)
