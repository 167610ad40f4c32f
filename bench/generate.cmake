# Outgoing-SLF generation: naive vs spherical harmonics vs wavelets (speed-up, error), and the
# material swap (generation + compression) on a 512 x 512 incoming SLF.
slf_add_bench(generate SOURCES generate.cpp DEPS slf::generate slf::compress)
