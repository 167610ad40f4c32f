# Block-compressed SLF weights (BC4 / BC5) and zstd files against today's HALF default: GPU
# bytes, file bytes, relative RMS, compression and frame time, in one run (bench/block_weights.cpp).
if(TARGET slf::render)
  slf_add_bench(block_weights SOURCES block_weights.cpp DEPS slf::render slf::compress)
endif()
