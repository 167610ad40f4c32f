// libFuzzer target "env_map": what it reads is fuzz/harness.h's feed_env_map().
#include "harness.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    slf::fuzz::feed_env_map(data, size, [](auto&& call) { slf::fuzz::expect_error_or_success(call); });
    return 0;
}
