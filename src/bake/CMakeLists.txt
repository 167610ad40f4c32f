find_package(embree 3.13 REQUIRED CONFIG GLOBAL)
slf_add_module(bake
  SOURCES direction_cells.cpp path_tracer.cpp photons.cpp checkpoint.cpp bake.cpp quality.cpp
  DEPS slf::scene slf::slf slf::material slf::dist embree)
