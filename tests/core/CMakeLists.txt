slf_add_test(core SOURCES test_core.cpp DEPS slf::core)
