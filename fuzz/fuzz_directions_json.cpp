// libFuzzer target "directions_json": what it reads is fuzz/harness.h's feed_directions_json().
#include "harness.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    slf::fuzz::feed_directions_json(data, size, [](auto&& call) { slf::fuzz::expect_error_or_success(call); });
    return 0;
}
