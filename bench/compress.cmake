# Compression benchmark: paper-scale local PCA end to end with its stage breakdown against the
# converged reference schedule, the reassignment pass against SGEMM (whole and
# blocked into a cache-resident buffer), thread speed-up, compression ratios and the path-traced
# cushion Lo, local PCA vs global PCA at equal bytes.
slf_add_bench(compress SOURCES bench_compress.cpp DEPS slf::compress slf::generate slf::bake slf::scene slf::material)
