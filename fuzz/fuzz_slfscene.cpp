// libFuzzer target "slfscene": what it reads is fuzz/harness.h's feed_slfscene().
#include "harness.h"

#include <cstdlib>

// SLF_FUZZ_WRITE_SEEDS=DIR: write the seed corpus with the library's own writer (for the
// fixed source stamp / job / package the target reads with), then exit (fuzz/make_corpus.sh).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    if (const char* dir = std::getenv("SLF_FUZZ_WRITE_SEEDS")) {
        slf::fuzz::write_slfscene_seeds(dir);
        std::exit(0);
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    slf::fuzz::feed_slfscene(data, size, [](auto&& call) { slf::fuzz::expect_error_or_success(call); });
    return 0;
}
