slf_add_test(bake SOURCES test_bake.cpp test_reference.cpp DEPS slf::bake slf::generate)
