// libFuzzer target "fit_checkpoint": what it reads is fuzz/harness.h's feed_fit_checkpoint().
#include "harness.h"

#include <cstdlib>

// SLF_FUZZ_WRITE_SEEDS=DIR: write the seed corpus (the fixture fit's checkpoint after every
// iteration, and finished) with the library's own writer, then exit (fuzz/make_corpus.sh).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    if (const char* dir = std::getenv("SLF_FUZZ_WRITE_SEEDS")) {
        slf::fuzz::write_fit_checkpoint_seeds(dir);
        std::exit(0);
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    slf::fuzz::feed_fit_checkpoint(data, size, [](auto&& call) { slf::fuzz::expect_error_or_success(call); });
    return 0;
}
