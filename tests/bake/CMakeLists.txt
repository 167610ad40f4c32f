slf_add_test(bake SOURCES test_bake.cpp test_reference.cpp test_direct_light.cpp test_shared.cpp test_adaptive.cpp test_textured_bake.cpp test_material_maps.cpp DEPS slf::bake slf::generate)
