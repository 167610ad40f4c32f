if(TARGET slf::render)
  slf_add_bench(render SOURCES render.cpp DEPS slf::render)
endif()
