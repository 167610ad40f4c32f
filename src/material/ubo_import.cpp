// Import of folders of per-(light, view) images named by their angles, as the Bonn BTF database
// distributes its UBO2003 materials: G. Mueller, J. Meseth, M. Sattler, R. Sarlette and R. Klein,
// 2005, "Acquisition, Synthesis and Rendering of Bidirectional Texture Functions".
#include "slf/material/ubo_import.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/memory_limit.h"
#include "slf/core/parallel.h"
#include "slf/directions/frame.h"
#include "slf/material/btf_io.h"
#include "slf/slf/exr_io.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#endif
#include <stb/stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <regex>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr float kAngleMatchDeg = 0.01f;  // two names within this are the same angle

struct Angles {
    float theta = 0, phi = 0;
    bool operator<(const Angles& o) const {
        if (std::abs(theta - o.theta) > kAngleMatchDeg) return theta < o.theta;
        if (std::abs(phi - o.phi) > kAngleMatchDeg) return phi < o.phi;
        return false;
    }
};

struct Entry {
    Angles light, view;
    fs::path path;
};

RgbaImage load_image(const fs::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".exr") return read_rgba_exr(path);
    int w = 0, h = 0, n = 0;
    unsigned char* pixels = stbi_load(path.c_str(), &w, &h, &n, 3);
    if (!pixels) throw Error(path.string(), "a readable PNG or JPEG image", stbi_failure_reason() ? stbi_failure_reason() : "unreadable");
    RgbaImage img;
    img.width = w, img.height = h;
    img.rgba.resize(static_cast<std::size_t>(w) * h * 4);
    const auto& lut = srgb8_to_linear_table();
    for (std::size_t i = 0; i < static_cast<std::size_t>(w) * h; ++i) {
        for (int c = 0; c < 3; ++c) img.rgba[i * 4 + c] = lut[pixels[i * 3 + c]];
        img.rgba[i * 4 + 3] = 1;
    }
    stbi_image_free(pixels);
    return img;
}

Vec3f direction_of(const Angles& a) { return direction_from_angles(radians(a.theta), radians(a.phi)); }

std::string angle_text(float deg) {
    const float r = std::round(deg);
    if (std::abs(deg - r) < kAngleMatchDeg) return fmt::format("{:03d}", static_cast<int>(r));
    return fmt::format("{:05.1f}", deg);
}

}  // namespace

std::string ubo_file_name(const Vec3f& light_local, const Vec3f& view_local, const std::string& extension) {
    auto angles = [](const Vec3f& d) {
        float t = degrees(theta_of(d)), p = degrees(phi_of(d));
        if (t < kAngleMatchDeg) p = 0;
        if (p >= 360.0f - kAngleMatchDeg) p = 0;
        return std::pair{t, p};
    };
    auto [tl, pl] = angles(light_local);
    auto [tv, pv] = angles(view_local);
    return fmt::format("tl{}_pl{}_tv{}_pv{}{}", angle_text(tl), angle_text(pl), angle_text(tv), angle_text(pv), extension);
}

Btf import_ubo_folder(const fs::path& dir, const UboImportOptions& options) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(dir.string(), "a folder of per-(light, view) images", "no such folder");
    // Tokens in any order, e.g. tl015_pl060_tv030_pv120.exr (the UBO2003 naming).
    static const std::regex kToken(R"((tl|pl|tv|pv)(\d+(?:\.\d+)?))", std::regex::icase);
    std::vector<Entry> entries;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg") continue;
        const std::string stem = e.path().stem().string();
        float v[4] = {0, 0, 0, 0};
        int seen = 0;
        for (auto it = std::sregex_iterator(stem.begin(), stem.end(), kToken); it != std::sregex_iterator(); ++it) {
            std::string key = (*it)[1].str();
            std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
            const int slot = key == "tl" ? 0 : key == "pl" ? 1 : key == "tv" ? 2 : 3;
            // Digits only (the pattern), so the parse fails only by overflow: refused, named.
            const std::string digits = (*it)[2].str();
            const auto [end, err] = std::from_chars(digits.data(), digits.data() + digits.size(), v[slot]);
            if (err != std::errc() || end != digits.data() + digits.size() || !std::isfinite(v[slot]))
                throw Error(e.path().string(), "angles in degrees that a float holds", fmt::format("'{}'", digits));
            seen |= 1 << slot;
        }
        if (seen != 15) continue;
        if (v[0] > 90 || v[2] > 90)
            throw Error(e.path().string(), "light and view elevations theta <= 90 degrees", fmt::format("tl {} tv {}", v[0], v[2]));
        Entry entry{{v[0], std::fmod(v[1], 360.0f)}, {v[2], std::fmod(v[3], 360.0f)}, e.path()};
        if (entry.light.theta < kAngleMatchDeg) entry.light.phi = 0;
        if (entry.view.theta < kAngleMatchDeg) entry.view.phi = 0;
        entries.push_back(entry);
    }
    if (entries.empty()) throw Error(dir.string(), "images named tl<THETA>_pl<PHI>_tv<THETA>_pv<PHI>.(exr|png|jpg)", "no such images");
    std::map<Angles, std::size_t> light_index, view_index;
    for (const auto& e : entries) light_index.emplace(e.light, 0), view_index.emplace(e.view, 0);
    std::vector<Vec3f> light_dirs, view_dirs;
    for (auto& [a, i] : light_index) i = light_dirs.size(), light_dirs.push_back(direction_of(a));
    for (auto& [a, i] : view_index) i = view_dirs.size(), view_dirs.push_back(direction_of(a));
    const std::size_t l_count = light_dirs.size(), v_count = view_dirs.size();
    std::vector<const Entry*> grid(l_count * v_count, nullptr);
    for (const auto& e : entries) {
        const Entry*& slot = grid[light_index[e.light] * v_count + view_index[e.view]];
        if (slot)
            throw Error(dir.string(), "one image per (light, view) pair",
                        fmt::format("{} and {} for the same pair", slot->path.filename().string(), e.path.filename().string()));
        slot = &e;
    }
    std::size_t missing = 0;
    std::string first_missing;
    for (std::size_t l = 0; l < l_count; ++l)
        for (std::size_t v = 0; v < v_count; ++v)
            if (!grid[l * v_count + v] && missing++ == 0) first_missing = ubo_file_name(light_dirs[l], view_dirs[v], ".*");
    if (missing)
        throw Error(dir.string(), fmt::format("an image for each of the {} x {} (light, view) pairs", l_count, v_count),
                    fmt::format("{} missing images, the first {}", missing, first_missing));

    DirectionSet lights = DirectionSet::recognise(light_dirs), views = DirectionSet::recognise(view_dirs);
    // Named sets may order directions differently from (theta, phi): map ours onto theirs.
    auto remap = [](const DirectionSet& set, const std::vector<Vec3f>& ours) {
        std::vector<std::size_t> to(ours.size());
        for (std::size_t i = 0; i < ours.size(); ++i) {
            std::size_t best = 0;
            float bd = 1e9f;
            for (std::size_t j = 0; j < set.size(); ++j) {
                float d = (set.direction(j) - ours[i]).squaredNorm();
                if (d < bd) bd = d, best = j;
            }
            to[i] = best;
        }
        return to;
    };
    const std::vector<std::size_t> lmap = remap(lights, light_dirs), vmap = remap(views, view_dirs);

    const RgbaImage first = load_image(grid[0]->path);
    int w = first.width, h = first.height, factor = 1;
    if (options.max_side > 0)
        while (std::max(w, h) / factor > options.max_side) factor *= 2;
    const int bw = std::max(1, w / factor), bh = std::max(1, h / factor);
    // Before allocating: the BTF's size within every reader's bounds (btf_io.h, --max-memory).
    const std::uint64_t values = std::uint64_t(bw) * std::uint64_t(bh) * l_count * v_count * 3;
    if (values > kMaxBtfValues || values * sizeof(float) > memory_limit_bytes())
        throw Error(dir.string(),
                    fmt::format("a BTF of at most {} values within the memory limit ({} bytes, --max-memory)", kMaxBtfValues,
                                memory_limit_bytes()),
                    fmt::format("{} x {} texels x {} lights x {} views = {} values; use --max-side", bw, bh, l_count, v_count, values));
    Btf btf(bw, bh, lights, views);
    btf.set_name(dir.filename().string());
    parallel_for(grid.size(), 1, [&](std::size_t b, std::size_t e) {
        for (std::size_t g = b; g < e; ++g) {
            const Entry& entry = *grid[g];
            RgbaImage img = g == 0 ? first : load_image(entry.path);
            if (img.width != w || img.height != h)
                throw Error(entry.path.string(), fmt::format("{} x {} pixels like {}", w, h, grid[0]->path.filename().string()),
                            fmt::format("{} x {}", img.width, img.height));
            const std::size_t l = lmap[g / v_count], v = vmap[g % v_count];
            const float norm = options.scale / static_cast<float>(factor * factor);
            for (int y = 0; y < bh; ++y)
                for (int x = 0; x < bw; ++x) {
                    Vec3f sum(0, 0, 0);
                    for (int dy = 0; dy < factor; ++dy)
                        for (int dx = 0; dx < factor; ++dx) {
                            const float* p = &img.rgba[(static_cast<std::size_t>(y * factor + dy) * w + x * factor + dx) * 4];
                            sum += Vec3f(p[0], p[1], p[2]);
                        }
                    btf.set_value(static_cast<std::size_t>(y) * bw + x, l, v, sum * norm);
                }
        }
    });
    check_btf_values(btf, dir.string());
    return btf;
}

}  // namespace slf
