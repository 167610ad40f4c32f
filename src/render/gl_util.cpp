#include "slf/render/gl_util.h"

#include "slf/core/error.h"

#include <map>
#include <sstream>

namespace slf::gl {

// Defined in the generated shaders_embedded.cpp (src/render/embed_shaders.cmake).
const std::map<std::string_view, std::string_view>& embedded_shaders();

void delete_texture(GLuint id) { glDeleteTextures(1, &id); }
void delete_buffer(GLuint id) { glDeleteBuffers(1, &id); }
void delete_vertex_array(GLuint id) { glDeleteVertexArrays(1, &id); }
void delete_framebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
void delete_renderbuffer(GLuint id) { glDeleteRenderbuffers(1, &id); }
void delete_program(GLuint id) { glDeleteProgram(id); }

Texture create_texture(GLenum target) {
    GLuint id = 0;
    glCreateTextures(target, 1, &id);
    return Texture(id);
}
Buffer create_buffer() {
    GLuint id = 0;
    glCreateBuffers(1, &id);
    return Buffer(id);
}
VertexArray create_vertex_array() {
    GLuint id = 0;
    glCreateVertexArrays(1, &id);
    return VertexArray(id);
}
Framebuffer create_framebuffer() {
    GLuint id = 0;
    glCreateFramebuffers(1, &id);
    return Framebuffer(id);
}
Renderbuffer create_renderbuffer() {
    GLuint id = 0;
    glCreateRenderbuffers(1, &id);
    return Renderbuffer(id);
}

std::string_view shader_source(std::string_view name) {
    const auto& all = embedded_shaders();
    auto it = all.find(name);
    SLF_CHECK(it != all.end(), "no embedded shader '{}'", name);
    return it->second;
}

std::vector<std::string> shader_names() {
    std::vector<std::string> names;
    for (const auto& [k, v] : embedded_shaders()) names.emplace_back(k);
    return names;
}

namespace {

void expand(std::string_view name, std::string& out, int depth) {
    SLF_CHECK(depth < 8, "shader include nesting too deep at '{}'", name);
    std::istringstream in{std::string(shader_source(name))};
    int line_no = 0;
    for (std::string line; std::getline(in, line);) {
        ++line_no;
        if (line.rfind("#include \"", 0) == 0) {
            const auto end = line.find('"', 10);
            SLF_CHECK(end != std::string::npos, "bad #include in shader '{}'", name);
            expand(line.substr(10, end - 10), out, depth + 1);
            out += fmt::format("#line {}\n", line_no + 1);
        } else {
            out += line;
            out += '\n';
        }
    }
}

std::string shader_log(GLuint shader) {
    GLint n = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &n);
    std::string log(static_cast<std::size_t>(std::max(n, 1)), '\0');
    glGetShaderInfoLog(shader, n, nullptr, log.data());
    return log.c_str();
}

std::string program_log(GLuint program) {
    GLint n = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &n);
    std::string log(static_cast<std::size_t>(std::max(n, 1)), '\0');
    glGetProgramInfoLog(program, n, nullptr, log.data());
    return log.c_str();
}

}  // namespace

std::string assemble_shader(std::string_view name, const std::vector<std::string>& defines) {
    std::string out = "#version 450 core\n";
    for (const auto& d : defines) out += "#define " + d + "\n";
    out += "#line 1\n";
    expand(name, out, 0);
    return out;
}

Program::Program(const std::vector<ShaderStage>& stages) {
    m_program = ProgramHandle(glCreateProgram());
    std::vector<GLuint> shaders;
    auto cleanup = [&] {
        for (GLuint s : shaders) glDeleteShader(s);
    };
    for (const ShaderStage& st : stages) {
        GLuint s = glCreateShader(st.type);
        shaders.push_back(s);
        const char* src = st.source.c_str();
        glShaderSource(s, 1, &src, nullptr);
        glCompileShader(s);
        GLint ok = 0;
        glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
        if (!ok) {
            std::string log = shader_log(s);
            cleanup();
            throw Error("shaders/" + st.name, "a shader that compiles", log);
        }
        glAttachShader(m_program.id(), s);
    }
    glLinkProgram(m_program.id());
    GLint ok = 0;
    glGetProgramiv(m_program.id(), GL_LINK_STATUS, &ok);
    std::string log = ok ? std::string() : program_log(m_program.id());
    for (GLuint s : shaders) glDetachShader(m_program.id(), s);
    cleanup();
    if (!ok) {
        std::string names;
        for (const auto& st : stages) names += (names.empty() ? "" : " + ") + st.name;
        throw Error("shaders/" + names, "a program that links", log);
    }
}

GLint Program::uniform(const char* name) const { return glGetUniformLocation(m_program.id(), name); }

Program make_program(std::string_view vert, std::string_view frag, const std::vector<std::string>& defines) {
    return Program({{GL_VERTEX_SHADER, std::string(vert), assemble_shader(vert, defines)},
                    {GL_FRAGMENT_SHADER, std::string(frag), assemble_shader(frag, defines)}});
}

Program make_compute_program(std::string_view comp, const std::vector<std::string>& defines) {
    return Program({{GL_COMPUTE_SHADER, std::string(comp), assemble_shader(comp, defines)}});
}

GLint max_texture_size() {
    GLint v = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &v);
    return v;
}
GLint max_array_layers() {
    GLint v = 0;
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &v);
    return v;
}
GLint max_samples() {
    GLint v = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &v);
    return v;
}

}  // namespace slf::gl
