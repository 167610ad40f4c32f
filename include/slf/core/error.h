// Errors and contract checks (docs/conventions.md, "Failures").
//
// Two kinds of failure:
//  * contract violations (a bug in the caller) -> SLF_CHECK: prints file:line and aborts;
//  * bad data or environment (corrupt file, bad manifest, no GL, an output that cannot be
//    written: a full disk, a read-only folder) -> slf::Error, which carries the context a user
//    needs: which file, what was expected, what was found. The `slf` command exits 2 with it;
//    anything else that escapes (out of memory, an unexpected exception) exits 1.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace slf {

class Error : public std::runtime_error {
public:
    // "<where>: <message>", e.g. where = a file path.
    Error(std::string where, std::string message);
    // "<where>: expected <expected>, found <found>".
    Error(std::string where, std::string_view expected, std::string_view found);

    const std::string& where() const { return m_where; }

private:
    std::string m_where;
};

[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace slf

#define SLF_CHECK(cond, ...)                                                                        \
    do {                                                                                            \
        if (!(cond)) ::slf::check_failed(#cond, __FILE__, __LINE__, ::fmt::format("" __VA_ARGS__)); \
    } while (false)
