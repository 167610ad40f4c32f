#include "slf/core/fault_injection.h"

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <string>

namespace slf {

namespace {

struct KillAt {
    std::string name;
    long count = 0;  // 0: no fault injected
};

KillAt parse_kill_at() {
    KillAt k;
    const char* env = std::getenv("SLF_KILL_AT");
    if (!env) return k;
    const std::string text(env);
    const auto colon = text.rfind(':');
    if (colon == std::string::npos || colon == 0) return k;
    char* end = nullptr;
    const long n = std::strtol(text.c_str() + colon + 1, &end, 10);
    if (!end || *end != '\0' || n < 1) return k;
    k.name = text.substr(0, colon);
    k.count = n;
    return k;
}

}  // namespace

void fault_point(std::string_view name) {
    static const KillAt kill_at = parse_kill_at();
    static std::atomic<long> hits{0};
    if (kill_at.count == 0 || name != kill_at.name) return;
    if (hits.fetch_add(1, std::memory_order_relaxed) + 1 == kill_at.count) std::raise(SIGKILL);
}

}  // namespace slf
