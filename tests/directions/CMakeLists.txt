slf_add_test(directions SOURCES test_directions.cpp DEPS slf::directions)
