slf_add_test(core SOURCES test_core.cpp test_image.cpp DEPS slf::core)
