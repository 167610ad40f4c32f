slf_add_test(package SOURCES test_package.cpp DEPS slf::package)
