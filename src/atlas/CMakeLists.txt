slf_add_module(atlas
  SOURCES segment.cpp parameterize.cpp pack.cpp atlas_generator.cpp
  DEPS slf::scene Eigen3::Eigen)
