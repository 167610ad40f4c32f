slf_add_module(directions
  SOURCES frame.cpp parabolic.cpp direction_set.cpp resample.cpp
  DEPS slf::core)
