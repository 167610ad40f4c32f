slf_add_test(atlas SOURCES test_atlas.cpp DEPS slf::atlas)
