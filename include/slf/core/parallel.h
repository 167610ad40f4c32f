// Parallel loops (oneTBB). Results must not depend on the thread count: bodies write disjoint
// outputs, and reductions combine per-block partial results in block order.
#pragma once

#include <cstddef>
#include <functional>

namespace slf {

// Calls body(begin, end) over [0, n) in blocks of at most `grain` items, in parallel.
void parallel_for(std::size_t n, std::size_t grain, const std::function<void(std::size_t, std::size_t)>& body);

// Limits the number of worker threads for the lifetime of the returned object (0: all cores).
class ThreadLimit {
public:
    explicit ThreadLimit(int threads);
    ~ThreadLimit();
    ThreadLimit(const ThreadLimit&) = delete;
    ThreadLimit& operator=(const ThreadLimit&) = delete;

private:
    struct Impl;
    Impl* m_impl;
};

int hardware_threads();

}  // namespace slf
