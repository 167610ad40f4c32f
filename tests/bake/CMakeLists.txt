slf_add_test(bake SOURCES test_bake.cpp DEPS slf::bake)
