// BC4 / BC5 (RGTC) blocks: the CPU decoder (slf/compress/rgtc.h) against the GL driver's own
// decode, bit for bit -- what glGetTextureImage returns and what a shader's texelFetch sees --
// and the SLF material's block weights against the CPU reference renderer.
#include "gl_fixture.h"
#include "test_util.h"

#include "slf/compress/compressor.h"
#include "slf/compress/rgtc.h"
#include "slf/render/gl_util.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/slf_material.h"
#include "slf/slf/synth.h"

#include <cstdlib>
#include <cstring>
#include <random>

namespace slf {
namespace {

using RgtcGl = test::GlTest;

// Blocks of every kind: layer 0 every endpoint pair (r0, r1), each block's indices 0..7 twice
// over (shifted by one after the first 65536 blocks); then random bytes (both modes, every index, r0 ==
// r1) and the encoder's blocks of random and smooth data.
std::vector<std::uint8_t> test_blocks(int blocks_x, int blocks_y, int channels, int layers, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const int w = blocks_x * 4, h = blocks_y * 4;
    std::vector<std::uint8_t> out;
    for (int layer = 0; layer < layers; ++layer) {
        const std::size_t n = rgtc_image_bytes(w, h, channels);
        if (layer == 0) {
            for (std::size_t blk = 0; blk < n / kBc4BlockBytes; ++blk) {
                const std::uint32_t pair = static_cast<std::uint32_t>(blk % 65536u);
                std::uint64_t bits = 0;
                for (int i = 0; i < 16; ++i) bits |= static_cast<std::uint64_t>((i + static_cast<int>(blk / 65536u)) & 7) << (3 * i);
                out.push_back(static_cast<std::uint8_t>(pair >> 8));
                out.push_back(static_cast<std::uint8_t>(pair & 0xff));
                for (int i = 0; i < 6; ++i) out.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
            }
        } else if (layer % 2 == 1) {
            for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>(rng() & 0xff));
            out[out.size() - n] = out[out.size() - n + 1];  // one block with r0 == r1
        } else {
            std::vector<float> t(static_cast<std::size_t>(w) * h * channels), s(t.size(), 1.0f);
            for (std::size_t i = 0; i < t.size(); ++i)
                t[i] = i % 3 == 0 ? static_cast<float>(rng() % 256) : 127.5f + 120.0f * std::sin(0.05f * static_cast<float>(i));
            const std::vector<std::uint8_t> b = encode_rgtc_image(t, s, w, h, channels);
            out.insert(out.end(), b.begin(), b.end());
        }
    }
    return out;
}

const char* kFetchShader = R"(#version 450
layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0) uniform sampler2DArray u_tex;
layout(std430, binding = 0) writeonly buffer Out { vec2 o[]; };
uniform ivec3 u_size;
void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID.xy, 0);
    for (int l = 0; l < u_size.z; ++l) {
        p.z = l;
        o[(l * u_size.y + p.y) * u_size.x + p.x] = texelFetch(u_tex, p, 0).rg;
    }
}
)";

GLuint compile_fetch_program() {
    const GLuint sh = glCreateShader(GL_COMPUTE_SHADER);
    glShaderSource(sh, 1, &kFetchShader, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    EXPECT_TRUE(ok);
    const GLuint prog = glCreateProgram();
    glAttachShader(prog, sh);
    glLinkProgram(prog);
    glDeleteShader(sh);
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    EXPECT_TRUE(ok);
    return prog;
}

TEST_F(RgtcGl, DriverDecodeEqualsTheCpuDecoderBitForBit) {
    // 256 x 256 blocks a layer: every BC4 endpoint pair in layer 0 with every index (BC5: each
    // pair in red or in green).
    const int bx = 256, by = 256, w = bx * 4, h = by * 4, layers = 3;
    const GLuint prog = compile_fetch_program();
    for (int channels : {1, 2}) {
        const GLenum format = channels == 1 ? GL_COMPRESSED_RED_RGTC1 : GL_COMPRESSED_RG_RGTC2;
        const std::vector<std::uint8_t> blocks = test_blocks(bx, by, channels, layers, 11u + static_cast<std::uint32_t>(channels));
        const std::size_t layer_bytes = rgtc_image_bytes(w, h, channels);
        std::vector<std::uint8_t> expected;
        for (int l = 0; l < layers; ++l) {
            const std::vector<std::uint8_t> d = decode_rgtc_image(blocks.data() + static_cast<std::size_t>(l) * layer_bytes, w, h,
                                                                  channels);
            expected.insert(expected.end(), d.begin(), d.end());
        }

        // glCompressedTexImage2D of one layer, read back by the driver's decoder.
        GLuint tex2d = 0;
        glGenTextures(1, &tex2d);
        glBindTexture(GL_TEXTURE_2D, tex2d);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glCompressedTexImage2D(GL_TEXTURE_2D, 0, format, w, h, 0, static_cast<GLsizei>(layer_bytes), blocks.data());
        std::vector<std::uint8_t> back(static_cast<std::size_t>(w) * h * channels, 0);
        glGetTexImage(GL_TEXTURE_2D, 0, channels == 1 ? GL_RED : GL_RG, GL_UNSIGNED_BYTE, back.data());
        glDeleteTextures(1, &tex2d);
        EXPECT_TRUE(std::equal(back.begin(), back.end(), expected.begin())) << "glGetTexImage, channels " << channels;

        // The renderer's layout: a 2D array, sampled by a shader.
        gl::Texture tex = gl::create_texture(GL_TEXTURE_2D_ARRAY);
        glTextureStorage3D(tex.id(), 1, format, w, h, layers);
        glCompressedTextureSubImage3D(tex.id(), 0, 0, 0, 0, w, h, layers, format, static_cast<GLsizei>(blocks.size()), blocks.data());
        glTextureParameteri(tex.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(tex.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        gl::Buffer buf = gl::create_buffer();
        const std::size_t n = static_cast<std::size_t>(w) * h * layers;
        glNamedBufferData(buf.id(), static_cast<GLsizeiptr>(n * 2 * sizeof(float)), nullptr, GL_DYNAMIC_READ);
        glUseProgram(prog);
        glUniform3i(glGetUniformLocation(prog, "u_size"), w, h, layers);
        glBindTextureUnit(0, tex.id());
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, buf.id());
        glDispatchCompute(static_cast<GLuint>(w / 8), static_cast<GLuint>(h / 8), 1);
        glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
        std::vector<float> got(n * 2);
        glGetNamedBufferSubData(buf.id(), 0, static_cast<GLsizeiptr>(got.size() * sizeof(float)), got.data());
        std::size_t mismatches = 0;
        for (std::size_t i = 0; i < n; ++i)
            for (int c = 0; c < channels; ++c) {
                // llvmpipe's unorm8 -> float: code * (1 / 255) in float.
                const float want = static_cast<float>(expected[i * static_cast<std::size_t>(channels) + static_cast<std::size_t>(c)]) *
                                   (1.0f / 255.0f);
                const float have = got[i * 2 + static_cast<std::size_t>(c)];
                std::uint32_t a = 0, b = 0;
                std::memcpy(&a, &want, 4), std::memcpy(&b, &have, 4);
                if (a != b && mismatches++ < 5)
                    ADD_FAILURE() << "texel " << i << " channel " << c << ": CPU " << want << " GL " << have << " (channels " << channels
                                  << ")";
            }
        EXPECT_EQ(mismatches, 0u) << "channels " << channels;
    }
    glDeleteProgram(prog);
    glUseProgram(0);
}

TEST_F(RgtcGl, ContextSamplesBothBlockFormats) {
    EXPECT_TRUE(gl_can_sample(WeightEncoding::Bc4));
    EXPECT_TRUE(gl_can_sample(WeightEncoding::Bc5));
    EXPECT_TRUE(gl_can_sample(WeightEncoding::Half));
}

// A context that cannot sample the file's block format: one clear error naming the format.
TEST_F(RgtcGl, UnsampledBlockFormatIsAClearError) {
    CompressOptions o;
    o.fit.clusters = 4, o.fit.components = 2, o.fit.max_iterations = 2, o.encoding = WeightEncoding::Bc5;
    SynthObject obj;
    const CompressedSlf slfc = compress(obj.make_slf(16, 16, DirectionSet::parabolic(4)), o).compressed;
    const TriangleMesh t = obj.make_mesh(8);
    Mesh m;
    m.positions = t.positions, m.normals = t.normals, m.uvs = t.uvs, m.triangles = t.triangles;
    const Mesh mesh = prepare_mesh_for_rendering(m, "synth mesh");
    ::setenv("SLF_GL_DENY_FORMATS", "bc4,bc5", 1);
    try {
        SlfMaterial material(slfc, mesh, "obj.slfc");
        ADD_FAILURE() << "a denied format was uploaded";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("obj.slfc"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("GL_COMPRESSED_RG_RGTC2"), std::string::npos) << e.what();
    }
    ::unsetenv("SLF_GL_DENY_FORMATS");
    EXPECT_NO_THROW(SlfMaterial(slfc, mesh, "obj.slfc"));
}

}  // namespace
}  // namespace slf
