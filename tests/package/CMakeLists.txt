slf_add_test(package SOURCES test_package.cpp test_import.cpp test_interior.cpp DEPS slf::package)
