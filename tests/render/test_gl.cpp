// GL contexts, debug output, embedded shaders, HDR framebuffers and EXR readback, frame timers.
#include "gl_fixture.h"
#include "test_util.h"

#include "slf/render/frame_timer.h"
#include "slf/render/framebuffer.h"
#include "slf/render/gl_util.h"

#include <cstdlib>

namespace slf {
namespace {

using Gl = test::GlTest;

TEST_F(Gl, ContextIsOpenGl45Core) {
    const GlInfo& info = context().info();
    EXPECT_FALSE(info.renderer.empty());
    EXPECT_GE(epoxy_gl_version(), 45) << info.summary();
    GLint mask = 0;
    glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &mask);
    EXPECT_TRUE(mask & GL_CONTEXT_CORE_PROFILE_BIT);
    EXPECT_TRUE(info.platform == "egl-surfaceless" || info.platform == "egl-device") << info.platform;
}

TEST(GlContextErrors, UnavailableVersionPlatformOrDeviceIsAClearError) {
    ContextOptions o;
    o.major = 9, o.minor = 9;
    try {
        create_headless_context(o);
        FAIL() << "a 9.9 context was created";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("9.9"), std::string::npos) << e.what();
    }
    EXPECT_THROW(parse_egl_platform("wayland", "SLF_EGL_PLATFORM"), Error);
    ::setenv("SLF_EGL_PLATFORM", "device", 1);
    ::setenv("SLF_EGL_DEVICE", "99", 1);
    try {
        create_headless_context();
        ADD_FAILURE() << "device 99 accepted";
    } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_TRUE(m.find("SLF_EGL_DEVICE") != std::string::npos || m.find("EGL") != std::string::npos) << m;
    }
    ::setenv("SLF_EGL_PLATFORM", "nonsense", 1);
    EXPECT_THROW(create_headless_context(), Error);
    ::unsetenv("SLF_EGL_PLATFORM");
    ::unsetenv("SLF_EGL_DEVICE");
}

TEST(GlContextErrors, DebugOutputBecomesAnError) {
    ContextOptions o;
    o.debug = true;
    std::unique_ptr<GlContext> ctx;
    std::optional<std::string> why;
    try {
        ctx = create_headless_context(o);
    } catch (const Error& e) {
        why = std::string("no GL 4.5 context: ") + e.what();
    }
    SLF_SKIP_WITHOUT_GL(why);
    ASSERT_TRUE(ctx->debug());
    glBindTexture(GL_TEXTURE_2D, 987654);  // not a name from glGen/glCreate: invalid in core
    try {
        ctx->check_errors("invalid bind");
        FAIL() << "no error reported";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("GL_INVALID_OPERATION"), std::string::npos) << e.what();
    }
    EXPECT_NO_THROW(ctx->check_errors("after clearing"));
}

TEST_F(Gl, EveryEmbeddedShaderCompiles) {
    const auto names = gl::shader_names();
    EXPECT_GE(names.size(), 8u);
    for (const std::string& n : names) {
        if (n.ends_with(".glsl")) continue;
        const GLenum type = n.ends_with(".vert") ? GL_VERTEX_SHADER : n.ends_with(".frag") ? GL_FRAGMENT_SHADER : GL_COMPUTE_SHADER;
        const std::string src = gl::assemble_shader(
            n, {"SLF_K 4", "SLF_LAYERS 1", "SLF_FILTER 1", "SLF_VIEW 0", "SLF_TILE 8", "SLF_TARGETS 4", "SLF_CHAIN 1"});
        GLuint s = glCreateShader(type);
        const char* p = src.c_str();
        glShaderSource(s, 1, &p, nullptr);
        glCompileShader(s);
        GLint ok = 0;
        glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
        EXPECT_TRUE(ok) << n;
        glDeleteShader(s);
    }
    // A broken program names its file and carries the compiler log.
    try {
        gl::make_program("mesh.vert", "slf.frag");  // without SLF_K
        FAIL() << "compiled without SLF_K";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("slf.frag"), std::string::npos) << e.what();
    }
}

TEST_F(Gl, FrameTimerReportsFinishedFramesWithoutWaiting) {
    FrameTimer timer;
    EXPECT_FALSE(timer.poll());  // nothing timed yet
    HdrFramebuffer fb(256, 256, 1);
    const float c[4] = {1, 2, 3, 1};
    // More frames than slots, never polled: the oldest results are dropped, the newest kept.
    for (int i = 0; i < FrameTimer::kSlots + 2; ++i) {
        timer.begin();
        fb.begin();
        glClearBufferfv(GL_COLOR, 0, c);
        fb.resolve();
        timer.end();
    }
    glFinish();
    const std::optional<double> ms = timer.poll();
    ASSERT_TRUE(ms.has_value());
    EXPECT_GE(*ms, 0.0);
    EXPECT_LT(*ms, 10000.0);
    EXPECT_FALSE(timer.poll());  // each result is reported once
    context().check_errors("frame timer");
}

TEST_F(Gl, HdrFramebufferKeepsValuesAboveOneAndWritesExr) {
    for (int samples : {1, 4}) {
        HdrFramebuffer fb(17, 9, samples);
        fb.begin();
        glEnable(GL_SCISSOR_TEST);
        glScissor(0, 0, 17, 3);  // bottom rows in GL = last rows of the image
        const float c[4] = {12.5f, 0.25f, 1000.0f, 1.0f};
        glClearBufferfv(GL_COLOR, 0, c);
        glDisable(GL_SCISSOR_TEST);
        fb.resolve();
        const RgbaImage img = fb.read();
        ASSERT_EQ(img.width, 17);
        EXPECT_FLOAT_EQ(img.rgba[(8 * 17 + 3) * 4 + 0], 12.5f);
        EXPECT_FLOAT_EQ(img.rgba[(8 * 17 + 3) * 4 + 2], 1000.0f);
        EXPECT_FLOAT_EQ(img.rgba[0], 0.0f);  // top row untouched
        const auto dir = test::scratch_dir();
        write_rgba_exr(dir / "hdr.exr", img, ExrPixelType::Half);
        const RgbaImage back = read_rgba_exr(dir / "hdr.exr");
        EXPECT_FLOAT_EQ(back.rgba[(8 * 17 + 3) * 4 + 0], 12.5f);
    }
    EXPECT_THROW(HdrFramebuffer(16, 16, 4096), Error);
}

}  // namespace
}  // namespace slf
