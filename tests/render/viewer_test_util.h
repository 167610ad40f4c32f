// What the viewer tests (a GLX window under Xvfb, compared with headless EGL renders) need from
// the machine (they skip without it through SLF_SKIP_WITHOUT_GL, test_util.h).
#pragma once

#include "slf/core/error.h"
#include "slf/render/gl_context.h"
#include "test_util.h"

#include <cstdlib>
#include <optional>
#include <string>

namespace slf::test {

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
