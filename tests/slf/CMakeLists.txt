slf_add_test(slf SOURCES test_slf.cpp test_exr_io.cpp test_view_folder.cpp test_synth.cpp test_provenance.cpp DEPS slf::slf slf::dist)
