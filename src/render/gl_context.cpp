#include "slf/render/gl_context.h"

// epoxy must come before any EGL or GL header.
#include <epoxy/gl.h>
#include <epoxy/egl.h>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "slf/core/error.h"

#include <cstdlib>
#include <cstring>
#include <mutex>

namespace slf {

namespace {

constexpr std::size_t kMaxDebugErrors = 64;

std::string env(const char* name) {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
}

bool has_extension(const char* list, const char* ext) {
    if (!list) return false;
    const std::size_t n = std::strlen(ext);
    for (const char* p = list; (p = std::strstr(p, ext)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string egl_error_name(EGLint e) {
    switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return fmt::format("EGL error 0x{:x}", e);
    }
}

std::string gl_error_name(GLenum e) {
    switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return fmt::format("GL error 0x{:x}", e);
    }
}

// Never lets an exception escape into the driver.
void GLAPIENTRY debug_callback(GLenum /*source*/, GLenum type, GLuint id, GLenum severity, GLsizei length, const GLchar* message,
                               const void* user) noexcept {
    if (type != GL_DEBUG_TYPE_ERROR && severity != GL_DEBUG_SEVERITY_HIGH) return;
    try {
        auto* log = static_cast<GlDebugLog*>(const_cast<void*>(user));
        if (log->errors.size() >= kMaxDebugErrors) {
            ++log->dropped;
            return;
        }
        std::string text = length >= 0 ? std::string(message, static_cast<std::size_t>(length)) : std::string(message);
        log->errors.push_back(fmt::format("GL debug [{}]: {}", id, text));
    } catch (...) {
    }
}

class EglContext final : public GlContext {
public:
    explicit EglContext(const ContextOptions& options);
    ~EglContext() override;
    void make_current() override;

private:
    EGLDisplay m_display = EGL_NO_DISPLAY;
    EGLContext m_context = EGL_NO_CONTEXT;
};

struct DeviceChoice {
    EGLDeviceEXT device = nullptr;
    std::string description;
};

std::vector<EGLDeviceEXT> enumerate_devices() {
    std::vector<EGLDeviceEXT> devices;
    EGLint n = 0;
    if (!eglQueryDevicesEXT(0, nullptr, &n) || n <= 0) return devices;
    devices.resize(static_cast<std::size_t>(n));
    if (!eglQueryDevicesEXT(n, devices.data(), &n)) return {};
    devices.resize(static_cast<std::size_t>(n));
    return devices;
}

std::string describe_device(EGLDeviceEXT d) {
    const char* ext = eglQueryDeviceStringEXT(d, EGL_EXTENSIONS);
    std::string s = ext ? ext : "";
    if (has_extension(ext, "EGL_EXT_device_drm")) {
        const char* file = eglQueryDeviceStringEXT(d, EGL_DRM_DEVICE_FILE_EXT);
        if (file) s = std::string(file) + " (" + s + ")";
    }
    return s;
}

bool is_nvidia(EGLDeviceEXT d) { return has_extension(eglQueryDeviceStringEXT(d, EGL_EXTENSIONS), "EGL_NV_device_cuda"); }

EglContext::EglContext(const ContextOptions& options) {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client) throw Error("EGL", "an EGL library with client extensions (libEGL, Mesa or NVIDIA)", "none");
    const bool can_surfaceless = has_extension(client, "EGL_MESA_platform_surfaceless");
    const bool can_device = has_extension(client, "EGL_EXT_platform_device") &&
                            (has_extension(client, "EGL_EXT_device_enumeration") || has_extension(client, "EGL_EXT_device_base"));

    EglPlatform platform = options.platform;
    if (platform == EglPlatform::Auto) {
        const std::string e = env("SLF_EGL_PLATFORM");
        platform = e.empty() ? EglPlatform::Auto : parse_egl_platform(e, "SLF_EGL_PLATFORM");
    }
    std::vector<EGLDeviceEXT> devices = can_device ? enumerate_devices() : std::vector<EGLDeviceEXT>{};
    if (platform == EglPlatform::Auto) {
        bool nvidia = false;
        for (EGLDeviceEXT d : devices) nvidia |= is_nvidia(d);
        platform = nvidia || (!can_surfaceless && !devices.empty()) ? EglPlatform::Device : EglPlatform::Surfaceless;
    }

    std::string device_description;
    if (platform == EglPlatform::Device) {
        if (!can_device) throw Error("EGL", "EGL_EXT_platform_device and EGL_EXT_device_enumeration", client);
        if (devices.empty()) throw Error("EGL device platform", "at least one EGL device", "none");
        std::size_t index = 0;
        const std::string want = env("SLF_EGL_DEVICE");
        if (!want.empty()) {
            char* end = nullptr;
            const unsigned long i = std::strtoul(want.c_str(), &end, 10);
            if (end == want.c_str() || *end != '\0' || i >= devices.size())
                throw Error("SLF_EGL_DEVICE", fmt::format("a device index below {}", devices.size()), want);
            index = i;
        } else {
            for (std::size_t i = 0; i < devices.size(); ++i)
                if (is_nvidia(devices[i])) {
                    index = i;
                    break;
                }
        }
        device_description = fmt::format("device {} of {}: {}", index, devices.size(), describe_device(devices[index]));
        m_display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[index], nullptr);
    } else {
        if (!can_surfaceless) throw Error("EGL", "EGL_MESA_platform_surfaceless (Mesa's libEGL)", client);
        m_display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    }
    const std::string where = platform == EglPlatform::Device ? "EGL device platform" : "EGL surfaceless platform";
    if (m_display == EGL_NO_DISPLAY) throw Error(where, "a display", egl_error_name(eglGetError()));
    EGLint major = 0, minor = 0;
    if (!eglInitialize(m_display, &major, &minor)) throw Error(where, "eglInitialize to succeed", egl_error_name(eglGetError()));
    if (!eglBindAPI(EGL_OPENGL_API)) throw Error(where, "desktop OpenGL support (eglBindAPI)", egl_error_name(eglGetError()));

    EGLConfig config = nullptr;
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
    EGLint count = 0;
    if (!eglChooseConfig(m_display, config_attribs, &config, 1, &count) || count == 0) {
        const EGLint any_surface[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
        if (!eglChooseConfig(m_display, any_surface, &config, 1, &count) || count == 0) {
            const char* dext = eglQueryString(m_display, EGL_EXTENSIONS);
            if (!has_extension(dext, "EGL_KHR_no_config_context")) throw Error(where, "an EGL config with OpenGL support", "none");
            config = EGL_NO_CONFIG_KHR;
        }
    }
    std::vector<EGLint> attribs = {EGL_CONTEXT_MAJOR_VERSION,       options.major,
                                   EGL_CONTEXT_MINOR_VERSION,       options.minor,
                                   EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT};
    const bool debug = options.debug || env("SLF_GL_DEBUG") == "1";
    if (debug) attribs.insert(attribs.end(), {EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE});
    attribs.push_back(EGL_NONE);
    m_context = eglCreateContext(m_display, config, EGL_NO_CONTEXT, attribs.data());
    if (m_context == EGL_NO_CONTEXT) {
        const std::string err = egl_error_name(eglGetError());
        eglTerminate(m_display);
        throw Error(where, fmt::format("an OpenGL {}.{} core profile context", options.major, options.minor),
                    fmt::format("eglCreateContext refused it ({})", err));
    }
    if (!eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_context)) {
        const std::string err = egl_error_name(eglGetError());
        eglDestroyContext(m_display, m_context);
        eglTerminate(m_display);
        throw Error(where, "a surfaceless current context (EGL_KHR_surfaceless_context)", err);
    }
    ContextOptions o = options;
    o.debug = debug;
    initialise(o, platform == EglPlatform::Device ? "egl-device" : "egl-surfaceless");
    m_info.device = device_description;
}

EglContext::~EglContext() {
    if (m_display != EGL_NO_DISPLAY) {
        eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (m_context != EGL_NO_CONTEXT) eglDestroyContext(m_display, m_context);
        eglTerminate(m_display);
    }
}

void EglContext::make_current() {
    if (!eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_context))
        throw Error("EGL", "eglMakeCurrent to succeed", egl_error_name(eglGetError()));
}

// GLFW reports errors through a callback; keep the last one for the exception we throw.
std::mutex g_glfw_mutex;
std::string g_glfw_error;
int g_glfw_users = 0;

void glfw_error_callback(int code, const char* description) noexcept {
    try {
        std::lock_guard<std::mutex> lock(g_glfw_mutex);
        g_glfw_error = fmt::format("{} (0x{:x})", description ? description : "unknown", code);
    } catch (...) {
    }
}

std::string last_glfw_error() {
    std::lock_guard<std::mutex> lock(g_glfw_mutex);
    return g_glfw_error.empty() ? std::string("no error reported") : g_glfw_error;
}

}  // namespace

EglPlatform parse_egl_platform(const std::string& name, const std::string& where) {
    if (name == "auto") return EglPlatform::Auto;
    if (name == "surfaceless") return EglPlatform::Surfaceless;
    if (name == "device") return EglPlatform::Device;
    throw Error(where, "auto, surfaceless or device", "'" + name + "'");
}

std::string to_string(EglPlatform p) {
    switch (p) {
    case EglPlatform::Auto: return "auto";
    case EglPlatform::Surfaceless: return "surfaceless";
    case EglPlatform::Device: return "device";
    }
    return "?";
}

std::string GlInfo::summary() const {
    std::string s = fmt::format("{} | OpenGL {} | {}", renderer, version, platform);
    if (!device.empty()) s += " | " + device;
    return s;
}

GlContext::~GlContext() = default;

void GlContext::initialise(const ContextOptions& options, std::string platform) {
    auto str = [](GLenum name) {
        const GLubyte* s = glGetString(name);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    m_info.platform = std::move(platform);
    m_info.vendor = str(GL_VENDOR);
    m_info.renderer = str(GL_RENDERER);
    m_info.version = str(GL_VERSION);
    m_info.glsl_version = str(GL_SHADING_LANGUAGE_VERSION);
    const int version = epoxy_gl_version();
    if (version < options.major * 10 + options.minor || epoxy_is_desktop_gl() == 0)
        throw Error(m_info.platform, fmt::format("OpenGL {}.{} core profile", options.major, options.minor),
                    m_info.version.empty() ? std::string("no version string") : m_info.version);
    m_debug_enabled = options.debug;
    if (m_debug_enabled) {
        glEnable(GL_DEBUG_OUTPUT);
        glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
        glDebugMessageCallback(debug_callback, m_debug_log.get());
        glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, nullptr, GL_TRUE);
    }
}

void GlContext::check_errors(const std::string& where) {
    std::vector<std::string> problems;
    for (GLenum e; (e = glGetError()) != GL_NO_ERROR && problems.size() < 8;) problems.push_back(gl_error_name(e));
    for (auto& m : m_debug_log->errors) problems.push_back(m);
    if (m_debug_log->dropped) problems.push_back(fmt::format("{} more debug messages", m_debug_log->dropped));
    m_debug_log->errors.clear();
    m_debug_log->dropped = 0;
    if (problems.empty()) return;
    std::string found;
    for (auto& p : problems) found += (found.empty() ? "" : "; ") + p;
    throw Error(where, "no OpenGL errors", found);
}

std::unique_ptr<GlContext> create_headless_context(const ContextOptions& options) { return std::make_unique<EglContext>(options); }

GlfwWindowContext::GlfwWindowContext(const std::string& title, int width, int height, const ContextOptions& options, bool visible) {
    glfwSetErrorCallback(glfw_error_callback);
    if (!glfwInit()) throw Error("GLFW", "a display to open windows on (X11 or Wayland; Xvfb when headless)", last_glfw_error());
    ++g_glfw_users;
    const bool debug = options.debug || env("SLF_GL_DEBUG") == "1";
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, options.major);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, options.minor);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, debug ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_SRGB_CAPABLE, GLFW_FALSE);
    m_window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (!m_window) {
        const std::string err = last_glfw_error();
        if (--g_glfw_users == 0) glfwTerminate();
        throw Error("GLFW", fmt::format("a window with an OpenGL {}.{} core context", options.major, options.minor), err);
    }
    glfwMakeContextCurrent(m_window);
    glfwSwapInterval(0);
    ContextOptions o = options;
    o.debug = debug;
    try {
        initialise(o, "glfw");
    } catch (...) {
        glfwDestroyWindow(m_window);
        if (--g_glfw_users == 0) glfwTerminate();
        throw;
    }
}

GlfwWindowContext::~GlfwWindowContext() {
    if (m_window) glfwDestroyWindow(m_window);
    if (--g_glfw_users == 0) glfwTerminate();
}

void GlfwWindowContext::make_current() { glfwMakeContextCurrent(m_window); }

void GlfwWindowContext::swap_buffers() { glfwSwapBuffers(m_window); }

}  // namespace slf
