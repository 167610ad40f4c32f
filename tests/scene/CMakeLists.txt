slf_add_test(scene SOURCES test_scene.cpp DEPS slf::scene)
