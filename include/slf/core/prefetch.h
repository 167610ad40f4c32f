// Software prefetch of a span of memory, for loops that visit rows in an order the hardware
// prefetcher cannot follow (local PCA's rows in cluster order, the convolution's texels grouped
// by BTF texel).
#pragma once

#include <cstddef>

namespace slf {

// Asks for the cache lines of [p, p + bytes) (64-byte lines), to read (kWrite false) or to
// write. Always inlined: GCC finds a function whose only effect is prefetches pure and deletes
// the calls to it.
template <bool kWrite = false>
[[gnu::always_inline]] inline void prefetch_span(const void* p, std::size_t bytes) {
    if (bytes == 0) return;
    const char* first = static_cast<const char*>(p);
    const char* last = first + bytes - 1;
    for (const char* q = first; q <= last; q += 64) __builtin_prefetch(q, kWrite ? 1 : 0, 3);
    __builtin_prefetch(last, kWrite ? 1 : 0, 3);  // the last line when p is not line-aligned
}

}  // namespace slf
