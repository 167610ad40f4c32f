#include "slf/slf/contact_sheet.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/directions/frame.h"

#include <algorithm>
#include <cmath>

namespace slf {

namespace {}  // namespace

std::vector<std::size_t> contact_sheet_directions(const SurfaceLightField& slf, const ContactSheetOptions& o) {
    const DirectionSet& set = slf.directions();
    if (!o.directions.empty()) {
        for (auto d : o.directions)
            if (d >= set.size()) throw Error("--directions", fmt::format("direction indices below {}", set.size()), std::to_string(d));
        return o.directions;
    }
    std::vector<std::size_t> domain;
    for (size_t d = 0; d < set.size(); ++d)
        if (set.in_domain(d)) domain.push_back(d);
    size_t count = o.count == 0 ? std::min(domain.size(), ContactSheetOptions::kMaxSlices)
                                : std::min({o.count, domain.size(), ContactSheetOptions::kMaxSlices});
    std::vector<std::size_t> picked;
    for (size_t k = 0; k < count; ++k) {
        size_t idx = count == 1 ? 0 : k * (domain.size() - 1) / (count - 1);
        picked.push_back(domain[idx]);
    }
    picked.erase(std::unique(picked.begin(), picked.end()), picked.end());
    return picked;
}

Image8 make_contact_sheet(const SurfaceLightField& slf, const ContactSheetOptions& o) {
    const std::vector<std::size_t> picked = contact_sheet_directions(slf, o);
    SLF_CHECK(!picked.empty());
    // Tile size: the atlas box-filtered down so that its longest side is at most o.tile.
    const int w = slf.width(), h = slf.height();
    const int step = std::max(1, static_cast<int>(std::ceil(std::max(w, h) / static_cast<double>(o.tile))));
    const int tw = (w + step - 1) / step, th = (h + step - 1) / step;

    // Downsampled slices (linear), averaged over valid texels only.
    std::vector<std::vector<Vec3f>> tiles(picked.size(), std::vector<Vec3f>(static_cast<size_t>(tw) * th));
    std::vector<std::uint8_t> tile_valid(static_cast<size_t>(tw) * th, 0);
    std::vector<float> lums;
    for (size_t s = 0; s < picked.size(); ++s) {
        for (int ty = 0; ty < th; ++ty)
            for (int tx = 0; tx < tw; ++tx) {
                Vec3f sum = Vec3f::Zero();
                int n = 0;
                for (int y = ty * step; y < std::min(h, (ty + 1) * step); ++y)
                    for (int x = tx * step; x < std::min(w, (tx + 1) * step); ++x) {
                        size_t t = slf.texel_index(x, y);
                        if (!slf.valid(t)) continue;
                        Vec3f v = slf.radiance(t, picked[s]);
                        if (v.allFinite()) sum += v, ++n;
                    }
                size_t k = static_cast<size_t>(ty) * tw + tx;
                if (n > 0) {
                    tiles[s][k] = sum / static_cast<float>(n);
                    tile_valid[k] = 1;
                    lums.push_back(luminance(tiles[s][k]));
                }
            }
    }
    float scale = 1.0f;
    if (o.exposure_ev) {
        scale = std::exp2(*o.exposure_ev);
    } else if (!lums.empty()) {
        auto nth = lums.begin() + static_cast<std::ptrdiff_t>(0.99 * (lums.size() - 1));
        std::nth_element(lums.begin(), nth, lums.end());
        if (*nth > 0) scale = 0.9f / *nth;
    }

    const int columns = o.columns > 0 ? o.columns : static_cast<int>(std::ceil(std::sqrt(static_cast<double>(picked.size()))));
    const int rows = static_cast<int>((picked.size() + columns - 1) / columns);
    constexpr int kPad = 8, kLabel = 14;
    const int cell_w = std::max(tw, 120) + kPad, cell_h = th + kLabel + kPad;
    Image8 sheet(columns * cell_w + kPad, rows * cell_h + kPad, Rgb8{24, 24, 24});
    for (size_t s = 0; s < picked.size(); ++s) {
        int ox = kPad + static_cast<int>(s % columns) * cell_w;
        int oy = kPad + static_cast<int>(s / columns) * cell_h;
        for (int ty = 0; ty < th; ++ty)
            for (int tx = 0; tx < tw; ++tx) {
                size_t k = static_cast<size_t>(ty) * tw + tx;
                Rgb8 c;
                if (!tile_valid[k]) {
                    std::uint8_t g = ((tx / 4 + ty / 4) & 1) ? 48 : 64;  // gutter: a dim checker
                    c = {g, g, g};
                } else {
                    Vec3f v = tiles[s][k] * scale;
                    c = {encode_srgb8(v.x()), encode_srgb8(v.y()), encode_srgb8(v.z())};
                }
                sheet.at(ox + tx, oy + ty) = c;
            }
        const Vec3f& dir = slf.directions().direction(picked[s]);
        std::string label = fmt::format("#{} theta {:.0f} phi {:.0f}", picked[s], degrees(theta_of(dir)), degrees(phi_of(dir)));
        sheet.draw_text(ox, oy + th + 3, label, Rgb8{220, 220, 220});
    }
    return sheet;
}

}  // namespace slf
