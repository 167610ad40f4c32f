// Tone-mapping operators against reference values (computed independently from the published
// formulas), exposure, auto exposure, and the GPU pass against the CPU pass.
#include "gl_fixture.h"

#include "slf/render/framebuffer.h"
#include "slf/render/tonemap.h"
#include "slf/render/tonemap_pass.h"

#include <cmath>

namespace slf {
namespace {

constexpr float kReferenceTolerance = 2e-5f;  // float vs double evaluation of the formulas
constexpr int kGpuCodeTolerance = 1;          // 8-bit codes, GPU vs CPU
constexpr float kExposureTolerance = 1e-3f;   // EV, GPU float reduction vs CPU double

struct Reference {
    Vec3f in, reinhard, aces, neutral, agx;  // Reinhard with white point 4
};
const Reference kReferences[] = {
    {{0.18f, 0.18f, 0.18f},
     {0.1542585f, 0.1542585f, 0.1542585f},
     {0.2668989f, 0.2668989f, 0.2668989f},
     {0.1400000f, 0.1400000f, 0.1400000f},
     {0.2144674f, 0.2145327f, 0.2145367f}},
    {{1.0f, 1.0f, 1.0f},
     {0.5312500f, 0.5312500f, 0.5312500f},
     {0.8037975f, 0.8037975f, 0.8037975f},
     {0.8690909f, 0.8690909f, 0.8690909f},
     {0.5899770f, 0.5902072f, 0.5902215f}},
    {{1.0f, 0.5f, 0.1f},
     {0.6568249f, 0.3284125f, 0.0656825f},
     {0.8037975f, 0.6163070f, 0.1258397f},
     {0.8690909f, 0.4225289f, 0.0652792f},
     {0.6241500f, 0.4390840f, 0.1746965f}},
    {{4.0f, 2.0f, 0.5f},
     {1.3805737f, 0.6902869f, 0.1725717f},
     {0.9734171f, 0.9148551f, 0.6163070f},
     {0.9832558f, 0.6399514f, 0.3824731f},
     {0.8910261f, 0.7577887f, 0.4935170f}},
};

void expect_near(const Vec3f& a, const Vec3f& b, float tol, const std::string& what) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << " channel " << i;
}

TEST(ToneMap, OperatorsMatchReferenceValues) {
    for (const Reference& r : kReferences) {
        expect_near(tone_map(ToneMapper::Reinhard, r.in, 4.0f), r.reinhard, kReferenceTolerance, "reinhard");
        expect_near(tone_map(ToneMapper::Aces, r.in, 4.0f), r.aces, kReferenceTolerance, "aces");
        expect_near(tone_map(ToneMapper::Neutral, r.in, 4.0f), r.neutral, kReferenceTolerance, "neutral");
        expect_near(tone_map(ToneMapper::Agx, r.in, 4.0f), r.agx, kReferenceTolerance, "agx");
        expect_near(tone_map(ToneMapper::Clamp, r.in, 4.0f), r.in.cwiseMin(1.0f), 0.0f, "clamp");
    }
}

TEST(ToneMap, OperatorProperties) {
    // Reinhard extended maps the white point to exactly 1 and is the simple operator for W -> inf.
    EXPECT_NEAR(luminance(tone_map(ToneMapper::Reinhard, Vec3f::Constant(4.0f), 4.0f)), 1.0f, 1e-6f);
    EXPECT_NEAR(tone_map(ToneMapper::Reinhard, Vec3f::Constant(1.0f), 1e6f).x(), 0.5f, 1e-6f);
    for (ToneMapper op : kAllToneMappers) {
        expect_near(tone_map(op, Vec3f::Zero(), 4.0f), Vec3f::Zero(), 1e-3f, to_string(op) + " of black");
        expect_near(tone_map(op, Vec3f(-1, -2, -3), 4.0f), tone_map(op, Vec3f::Zero(), 4.0f), 0.0f, to_string(op) + " of negatives");
        // Monotonic in grey.
        float prev = -1;
        for (float x = 0.01f; x < 100.0f; x *= 1.5f) {
            const float y = tone_map(op, Vec3f::Constant(x), 4.0f).y();
            EXPECT_GE(y, prev - 1e-6f) << to_string(op) << " at " << x;
            prev = y;
        }
    }
    // Khronos PBR Neutral: identity below the compression start (after the offset), peak -> 1.
    EXPECT_NEAR(tone_map(ToneMapper::Neutral, Vec3f::Constant(0.5f), 4.0f).x(), 0.46f, 1e-6f);
    EXPECT_GT(tone_map(ToneMapper::Neutral, Vec3f::Constant(1e4f), 4.0f).x(), 0.999f);
}

TEST(ToneMap, NamesRoundTripAndBadNamesAreErrors) {
    for (ToneMapper op : kAllToneMappers) EXPECT_EQ(parse_tone_mapper(to_string(op), "t"), op);
    EXPECT_THROW(parse_tone_mapper("filmic", "--tonemap"), Error);
}

RgbaImage ramp_image(int w, int h) {
    RgbaImage img;
    img.width = w, img.height = h, img.has_alpha = true;
    img.rgba.resize(static_cast<std::size_t>(w) * h * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = &img.rgba[(static_cast<std::size_t>(y) * w + x) * 4];
            const float e = -8.0f + 14.0f * static_cast<float>(x) / static_cast<float>(w - 1);
            p[0] = std::exp2(e);
            p[1] = std::exp2(e) * (0.2f + 0.8f * static_cast<float>(y) / static_cast<float>(h - 1));
            p[2] = std::exp2(e) * (1.0f - 0.9f * static_cast<float>(y) / static_cast<float>(h - 1));
            p[3] = (x + y) % 7 == 0 ? 0.0f : 1.0f;  // some uncovered pixels
        }
    return img;
}

TEST(ToneMap, ExposureAndLogAverage) {
    RgbaImage img;
    img.width = 2, img.height = 1;
    img.rgba = {1, 1, 1, 1, 4, 4, 4, 1};
    const double expected = std::exp(0.5 * (std::log(1e-4 + 1.0) + std::log(1e-4 + 4.0)));
    EXPECT_NEAR(log_average_luminance(img), expected, 1e-9);
    EXPECT_NEAR(auto_exposure_ev(2.0, 0.18f), std::log2(0.09), 1e-6);
    ToneMapSettings s;
    s.auto_exposure = true;
    s.exposure_ev = 1.0f;
    EXPECT_NEAR(effective_exposure_ev(img, s), 1.0 + std::log2(0.18 / expected), 1e-5);
    // Uncovered pixels (alpha 0) do not count.
    img.rgba[7] = 0.0f;
    EXPECT_NEAR(log_average_luminance(img), 1.0 + 1e-4, 1e-6);
    // EV: +1 doubles the exposed value.
    ToneMapSettings clamp;
    clamp.op = ToneMapper::Clamp;
    clamp.exposure_ev = 1.0f;
    RgbaImage g;
    g.width = 1, g.height = 1, g.rgba = {0.25f, 0.25f, 0.25f, 1.0f};
    EXPECT_EQ(tone_map_image(g, clamp).at(0, 0).r, encode_srgb8(0.5f));
}

using ToneMapGpu = test::GlTest;

TEST_F(ToneMapGpu, EveryOperatorMatchesTheCpuPass) {
    const RgbaImage img = ramp_image(97, 33);
    gl::Texture tex = gl::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(tex.id(), 1, GL_RGBA32F, img.width, img.height);
    // Upload bottom row first, as the HDR framebuffer holds it.
    std::vector<float> flipped(img.rgba.size());
    const std::size_t row = static_cast<std::size_t>(img.width) * 4;
    for (int y = 0; y < img.height; ++y)
        std::copy_n(&img.rgba[static_cast<std::size_t>(img.height - 1 - y) * row], row, &flipped[static_cast<std::size_t>(y) * row]);
    glTextureSubImage2D(tex.id(), 0, 0, 0, img.width, img.height, GL_RGBA, GL_FLOAT, flipped.data());
    LdrTarget ldr(img.width, img.height);
    ToneMapPass pass;
    for (ToneMapper op : kAllToneMappers)
        for (bool automatic : {false, true}) {
            ToneMapSettings s;
            s.op = op;
            s.exposure_ev = 0.5f;
            s.auto_exposure = automatic;
            pass.run(tex.id(), img.width, img.height, s, ldr.framebuffer());
            const Image8 gpu = ldr.read();
            const Image8 cpu = tone_map_image(img, s);
            if (automatic) {
                EXPECT_NEAR(pass.last_exposure_ev(), effective_exposure_ev(img, s), kExposureTolerance);
            }
            int worst = 0;
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) {
                    const Rgb8 a = gpu.at(x, y), b = cpu.at(x, y);
                    worst = std::max({worst, std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
                }
            EXPECT_LE(worst, kGpuCodeTolerance) << to_string(op) << (automatic ? " auto" : "");
        }
    context().check_errors("tone map test");
}

}  // namespace
}  // namespace slf
