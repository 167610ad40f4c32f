# The designer's material swap at paper scale: the cushion's bake-derived incoming
# SLF at 1024 x 1024 over the 768 hemicube directions (cushion_li.h, cached), Li and each BTF
# projected once (reported separately), then convolution + local PCA compression, against a cold
# full fit.
slf_add_bench(swap SOURCES swap.cpp DEPS slf::generate slf::compress slf::bake slf::scene slf::material)
