slf_add_test(denoise SOURCES test_denoiser.cpp test_seams.cpp DEPS slf::denoise)
