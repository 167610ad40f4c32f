# The designer's material swap on a 512 x 512 incoming SLF: Li and each BTF projected once
# (reported separately), then convolution + local PCA compression, cold and warm-started from
# the previous material's clustering.
slf_add_bench(swap SOURCES swap.cpp DEPS slf::generate slf::compress)
