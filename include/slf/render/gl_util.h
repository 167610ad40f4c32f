// Small RAII wrappers for OpenGL objects and GLSL programs built from the embedded shaders.
// Every function here needs a current context (see gl_context.h).
#pragma once

#include <epoxy/gl.h>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace slf::gl {

// A GL object name with its deleter: Handle<glDeleteTextures-like>.
template <void (*Delete)(GLuint)>
class Handle {
public:
    Handle() = default;
    explicit Handle(GLuint id) : m_id(id) {}
    ~Handle() { reset(); }
    Handle(Handle&& o) noexcept : m_id(std::exchange(o.m_id, 0)) {}
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) reset(), m_id = std::exchange(o.m_id, 0);
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    GLuint id() const { return m_id; }
    explicit operator bool() const { return m_id != 0; }
    void reset() {
        if (m_id) Delete(m_id);
        m_id = 0;
    }

private:
    GLuint m_id = 0;
};

void delete_texture(GLuint id);
void delete_buffer(GLuint id);
void delete_vertex_array(GLuint id);
void delete_framebuffer(GLuint id);
void delete_renderbuffer(GLuint id);
void delete_program(GLuint id);

using Texture = Handle<delete_texture>;
using Buffer = Handle<delete_buffer>;
using VertexArray = Handle<delete_vertex_array>;
using Framebuffer = Handle<delete_framebuffer>;
using Renderbuffer = Handle<delete_renderbuffer>;
using ProgramHandle = Handle<delete_program>;

Texture create_texture(GLenum target);
Buffer create_buffer();
VertexArray create_vertex_array();
Framebuffer create_framebuffer();
Renderbuffer create_renderbuffer();

// Source of an embedded shader file (shaders/<name>); aborts on an unknown name (a bug).
std::string_view shader_source(std::string_view name);
// Names of all embedded shader files.
std::vector<std::string> shader_names();
// "#version 450 core", the defines, then the file with `#include "x"` lines replaced by the
// embedded file x (one level deep is enough for our shaders, nesting works too).
std::string assemble_shader(std::string_view name, const std::vector<std::string>& defines = {});

struct ShaderStage {
    GLenum type;
    std::string name;  // embedded file name, for messages
    std::string source;
};

// A linked program with a uniform location cache. Throws slf::Error naming the shader file
// with the compiler's or linker's log on failure.
class Program {
public:
    Program() = default;
    explicit Program(const std::vector<ShaderStage>& stages);
    GLuint id() const { return m_program.id(); }
    void use() const { glUseProgram(m_program.id()); }
    GLint uniform(const char* name) const;  // -1 when absent (optimised out)

private:
    ProgramHandle m_program;
};

// Vertex + fragment program from embedded files, with defines for both.
Program make_program(std::string_view vert, std::string_view frag, const std::vector<std::string>& defines = {});
Program make_compute_program(std::string_view comp, const std::vector<std::string>& defines = {});

GLint max_texture_size();
GLint max_array_layers();
GLint max_samples();

}  // namespace slf::gl
