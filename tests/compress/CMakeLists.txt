slf_add_test(compress
  SOURCES test_local_pca.cpp test_slfc.cpp test_rgtc.cpp test_compress_cli.cpp test_metrics.cpp test_lossless.cpp test_block_clusters.cpp
  DEPS slf::compress)
