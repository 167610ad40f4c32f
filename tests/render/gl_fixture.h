// A headless GL 4.5 context per test. Skips (with the reason) only when EGL cannot create a
// 4.5 core context on this machine; SLF_REQUIRE_GL=1 turns that skip into a failure.
#pragma once

#include "slf/core/error.h"
#include "slf/render/gl_context.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

namespace slf::test {

class GlTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::optional<std::string> why;
        try {
            m_context = create_headless_context();
        } catch (const Error& e) {
            why = std::string("EGL cannot create an OpenGL 4.5 core context here: ") + e.what();
        }
        SLF_SKIP_WITHOUT_GL(why);
    }
    void TearDown() override {
        if (m_context) {
            EXPECT_NO_THROW(m_context->check_errors("test teardown"));
        }
    }
    GlContext& context() { return *m_context; }

    std::unique_ptr<GlContext> m_context;
};

}  // namespace slf::test
