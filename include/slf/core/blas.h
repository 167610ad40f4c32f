// OpenBLAS called from inside parallel_for. Header-only: for the modules that link OpenBLAS
// (compress, generate); core itself does not.
#pragma once

#include <cblas.h>

#include <mutex>

namespace slf {

// The callers' threads do the parallel work: OpenBLAS must not start threads of its own (once
// per process, before the first BLAS call).
inline void single_threaded_blas() {
    static std::once_flag once;
    std::call_once(once, [] { openblas_set_num_threads(1); });
}

}  // namespace slf
