# The compressor needs OpenBLAS (cblas_sgemm / cblas_ssyrk and openblas_set_num_threads).
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
slf_add_module(compress
  SOURCES local_pca.cpp local_pca_kernels.cpp local_pca_stats.cpp local_pca_distributed.cpp kmeans_seeding.cpp
          warm_start_reduction.cpp fit_checkpoint.cpp local_pca_schedule.cpp
          compressed_slf.cpp rgtc.cpp block_clusters.cpp compressor.cpp lossless.cpp slfc_io.cpp metrics.cpp rd_study.cpp swap_schedule.cpp
  DEPS slf::slf slf::dist PkgConfig::OPENBLAS)
