# libFuzzer targets, one per reader (README, "Hardening"). Configured only with -DSLF_FUZZ=ON and
# clang: the top-level CMakeLists.txt then instruments every module (-fsanitize=fuzzer-no-link,
# address, undefined) and each target here links libFuzzer's main (-fsanitize=fuzzer).
# `make fuzz FUZZ_SECONDS=N` builds them in build-fuzz/ and runs each for N seconds.
# Every target includes harness.h (all readers), so every target links every reader's module.
set(SLF_FUZZ_DEPS slf::package slf::bake slf::generate slf::compress slf::material slf::scene slf::slf)
function(slf_add_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE slf_options ${SLF_FUZZ_DEPS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(slf_fuzzers fuzz_${name})
endfunction()

add_custom_target(slf_fuzzers)
foreach(target slf_exr slfc btf_exr projection_cache checkpoint fit_checkpoint scene_json directions_json obj gltf ubo_names env_map slfscene)
  slf_add_fuzzer(${target})
endforeach()
