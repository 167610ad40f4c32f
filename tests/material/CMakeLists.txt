slf_add_test(material SOURCES test_btf.cpp test_synthetic.cpp test_ubo_import.cpp DEPS slf::material)
