// libFuzzer target "obj": what it reads is fuzz/harness.h's feed_obj().
#include "harness.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    slf::fuzz::feed_obj(data, size, [](auto&& call) { slf::fuzz::expect_error_or_success(call); });
    return 0;
}
