slf_add_test(generate SOURCES test_spherical_harmonics.cpp test_hemisphere_haar.cpp test_generator.cpp
  DEPS slf::generate)
