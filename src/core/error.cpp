#include "slf/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace slf {

Error::Error(std::string where, std::string message)
    : std::runtime_error(where.empty() ? message : where + ": " + message), m_where(std::move(where)) {}

Error::Error(std::string where, std::string_view expected, std::string_view found)
    : Error(std::move(where), fmt::format("expected {}, found {}", expected, found)) {}

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
    std::fprintf(stderr, "%s:%d: check failed: %s%s%s\n", file, line, expr, msg.empty() ? "" : ": ", msg.c_str());
    std::fflush(stderr);
    std::abort();
}

}  // namespace slf
