// Storage for large numeric arrays (an SLF's values: hundreds of MB to GB).
//
// Fresh memory costs a page fault per 4 KiB page when it is first written: on the project's
// 2-core VM, about 1.2 s per GB with two threads writing (bench_compress's SLF, 805 MB, took
// longer to allocate than to decode from its file). Large buffers are therefore aligned to
// 2 MiB and advised for transparent huge pages (Linux madvise MADV_HUGEPAGE; honoured when
// /sys/kernel/mm/transparent_hugepage/enabled is "always" or "madvise", as on Debian): one fault
// per 2 MiB, and fewer TLB misses while they are read. Elsewhere, or below the threshold, plain
// malloc. The storage is uninitialised.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <type_traits>

namespace slf {

struct LargeBufferFree {
    void operator()(void* p) const noexcept { std::free(p); }
};
template <class T>
using LargeBuffer = std::unique_ptr<T[], LargeBufferFree>;

// Buffers from this size on are aligned to and advised for 2 MiB pages.
inline constexpr std::size_t kHugePageBufferBytes = std::size_t(32) << 20;

// Uninitialised storage for `bytes` bytes (at least 1); throws std::bad_alloc when there is none.
void* allocate_large_bytes(std::size_t bytes);

template <class T>
LargeBuffer<T> allocate_large(std::size_t count) {
    static_assert(std::is_trivially_default_constructible_v<T> && std::is_trivially_destructible_v<T>);
    return LargeBuffer<T>(static_cast<T*>(allocate_large_bytes(count * sizeof(T))));
}

}  // namespace slf
