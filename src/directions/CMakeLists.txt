slf_add_module(directions
  SOURCES frame.cpp parabolic.cpp direction_set.cpp hemisphere.cpp resample.cpp
  DEPS slf::core)
