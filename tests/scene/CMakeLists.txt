slf_add_test(scene SOURCES test_scene.cpp test_texture.cpp DEPS slf::scene)
