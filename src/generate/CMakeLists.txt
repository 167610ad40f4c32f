# Outgoing SLF generation from an incoming SLF and a BTF: naive quadrature, spherical harmonics,
# Haar wavelets; OpenBLAS SGEMMs for the projected convolution (Eigen for the projections); its texel shards over MPI ranks
# (generate_distributed.cpp, through slf/dist).
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
slf_add_module(generate
  SOURCES spherical_harmonics.cpp hemisphere_haar.cpp generator.cpp synthetic_incoming.cpp projection_cache.cpp
          generate_distributed.cpp
  DEPS slf::slf slf::material slf::dist nlohmann_json::nlohmann_json PkgConfig::OPENBLAS)
