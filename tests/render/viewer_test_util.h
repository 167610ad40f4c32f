// What the viewer tests (a GLX window under Xvfb, compared with headless EGL renders) need from
// the machine, and how they skip without it: only where SLF_REQUIRE_GL is not 1.
#pragma once

#include "slf/core/error.h"
#include "slf/render/gl_context.h"

#include <cstdlib>
#include <optional>
#include <string>

namespace slf::test {

inline bool gl_required() {
    const char* require = std::getenv("SLF_REQUIRE_GL");
    return require && std::string(require) == "1";
}

// Why the viewer cannot run here (no EGL 4.5 context for `slf render`, no xvfb-run for a GLX
// window), or nothing.
inline std::optional<std::string> no_gl_reason() {
    try {
        create_headless_context();
    } catch (const Error& e) {
        return std::string("EGL cannot create an OpenGL 4.5 core context: ") + e.what();
    }
    if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0) return std::string("xvfb-run missing (GLX under Xvfb)");
    return std::nullopt;
}

}  // namespace slf::test

// Skips the test with the reason, or fails it under SLF_REQUIRE_GL=1.
#define SLF_SKIP_WITHOUT_GL(reason_expr)                                          \
    if (const std::optional<std::string> why = (reason_expr)) {                   \
        if (::slf::test::gl_required()) FAIL() << "SLF_REQUIRE_GL=1 but " << *why; \
        GTEST_SKIP() << *why;                                                     \
    }
