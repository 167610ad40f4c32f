# Compression benchmark (issue 3 targets): paper-scale local PCA, reassignment vs SGEMM, thread
# speed-up, local PCA vs global PCA at equal bytes.
slf_add_bench(compress SOURCES bench_compress.cpp DEPS slf::compress)
