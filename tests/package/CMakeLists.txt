slf_add_test(package SOURCES test_package.cpp test_import.cpp DEPS slf::package)
