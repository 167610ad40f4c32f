// OpenGL 4.5 core contexts behind one interface: headless EGL (Mesa's surfaceless platform on
// machines without a GPU, NVIDIA's EGL device platform where one exists) and GLFW windows.
//
// Platform choice for headless contexts (environment variable SLF_EGL_PLATFORM):
//   auto (default)  EGL device with an NVIDIA device when one is enumerated (EGL_NV_device_cuda),
//                   else Mesa surfaceless, else the first EGL device
//   device          EGL_EXT_platform_device (device SLF_EGL_DEVICE=index, default: NVIDIA or 0)
//   surfaceless     EGL_MESA_platform_surfaceless
// GL debug output (KHR_debug) is on in debug builds and with SLF_GL_DEBUG=1: messages of type
// error are recorded by the callback (which never throws) and turned into slf::Error by
// GlContext::check_errors().
#pragma once

#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace slf {

enum class EglPlatform { Auto, Surfaceless, Device };
EglPlatform parse_egl_platform(const std::string& name, const std::string& where);
std::string to_string(EglPlatform p);

#ifdef NDEBUG
inline constexpr bool kGlDebugDefault = false;
#else
inline constexpr bool kGlDebugDefault = true;
#endif

struct ContextOptions {
    int major = 4, minor = 5;  // core profile
    bool debug = kGlDebugDefault;
    // Auto reads SLF_EGL_PLATFORM (unset: auto selection as above).
    EglPlatform platform = EglPlatform::Auto;
};

struct GlInfo {
    std::string platform;  // "egl-surfaceless", "egl-device", "glfw"
    std::string vendor, renderer, version, glsl_version;
    std::string device;           // EGL device description (device platform), empty otherwise
    std::string summary() const;  // "renderer | version | platform"
};

// Messages recorded by the debug callback. Owned by the context; the callback only appends.
struct GlDebugLog {
    std::vector<std::string> errors;
    std::size_t dropped = 0;
};

class GlContext {
public:
    virtual ~GlContext();
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    virtual void make_current() = 0;
    const GlInfo& info() const { return m_info; }
    bool debug() const { return m_debug_enabled; }

    // Throws slf::Error("<where>", ...) when glGetError() reports an error or the debug callback
    // recorded one since the last call; clears both.
    void check_errors(const std::string& where);

protected:
    GlContext() = default;
    // After the context is current: loads the info strings, checks the version, installs the
    // debug callback.
    void initialise(const ContextOptions& options, std::string platform);

    GlInfo m_info;
    bool m_debug_enabled = false;
    std::unique_ptr<GlDebugLog> m_debug_log = std::make_unique<GlDebugLog>();
};

// Creates a headless context and makes it current. Throws slf::Error when EGL is missing, the
// requested platform or device does not exist, or no context of the requested version exists.
std::unique_ptr<GlContext> create_headless_context(const ContextOptions& options = {});

// A GLFW window with its context, current after creation. Throws slf::Error when GLFW cannot
// initialise (no display) or the window cannot be created.
class GlfwWindowContext final : public GlContext {
public:
    GlfwWindowContext(const std::string& title, int width, int height, const ContextOptions& options = {}, bool visible = true);
    ~GlfwWindowContext() override;
    void make_current() override;
    GLFWwindow* window() const { return m_window; }
    void swap_buffers();

private:
    GLFWwindow* m_window = nullptr;
};

}  // namespace slf
