# Replays the fuzz findings (tests/data/fuzz/<target>/) through the same harness as the fuzz
# targets (fuzz/harness.h), in the normal (and the sanitizer) build.
slf_add_test(fuzz SOURCES test_fuzz_regressions.cpp
  DEPS slf::package slf::bake slf::generate slf::compress slf::material slf::scene slf::slf)
target_include_directories(test_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_compile_definitions(test_fuzz PRIVATE SLF_FUZZ_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data/fuzz")
