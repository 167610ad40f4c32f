#include "slf/slf/exr_io.h"

#include "slf/slf/exr_util.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/memory_limit.h"
#include "slf/core/parallel.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfInputPart.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartInputFile.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <ImfVecAttribute.h>

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr const char* kAttrFormat = "slf:format";
constexpr const char* kAttrVersion = "slf:version";
constexpr const char* kAttrDirectionSet = "slf:directionSet";
constexpr const char* kAttrDirectionCount = "slf:directionCount";
constexpr const char* kAttrAtlasSize = "slf:atlasSize";
constexpr const char* kAttrDirection = "slf:direction";
constexpr const char* kAttrDirectionIndex = "slf:directionIndex";
constexpr const char* kAttrSolidAngle = "slf:solidAngle";
constexpr const char* kFormatRaw = "slf-raw";
constexpr const char* kMaskPart = "mask";
constexpr const char* kMaskChannel = "valid";
// Reading views in bands of scanlines (read_slf_exr): at most this many bytes of decoded band
// (all views, float RGB), and at most this many rows; from 32 rows on, a multiple of 32 (ZIP's 16
// and PIZ's 32 scanlines per chunk), so that a band decodes whole chunks.
constexpr size_t kReadBandBytes = size_t(64) << 20;
constexpr size_t kMaxReadBandRows = 64;

std::string view_part_name(size_t d) { return fmt::format("view_{:03d}", d); }

template <class T>
const T* find_attr(const Imf::Header& h, const char* name) {
    return h.findTypedAttribute<T>(name);
}

ExrPixelType pixel_type_of(const fs::path& path, const Imf::Channel* ch, const std::string& name) {
    if (ch->type == Imf::HALF) return ExrPixelType::Half;
    if (ch->type == Imf::FLOAT) return ExrPixelType::Float;
    throw Error(path.string(), fmt::format("channel {} of type HALF or FLOAT", name), "type UINT");
}

}  // namespace

std::string to_string(ExrPixelType type) { return type == ExrPixelType::Half ? "half" : "float"; }

ExrCompression parse_compression(const std::string& name, const std::string& where) {
    if (name == "none") return ExrCompression::None;
    if (name == "zip") return ExrCompression::Zip;
    if (name == "piz") return ExrCompression::Piz;
    throw Error(where, "compression none, zip or piz", fmt::format("'{}'", name));
}

NonFinite find_non_finite(const float* values, std::size_t count) {
    constexpr std::size_t kBlock = std::size_t(1) << 20;
    std::vector<std::uint64_t> counts((count + kBlock - 1) / kBlock, 0);
    parallel_for(counts.size(), 1, [&](size_t b, size_t e) {
        for (size_t blk = b; blk < e; ++blk) {
            const size_t end = std::min(count, (blk + 1) * kBlock);
            for (size_t i = blk * kBlock; i < end; ++i) counts[blk] += !std::isfinite(values[i]);
        }
    });
    NonFinite out;
    for (auto c : counts) out.count += c;
    if (out.count == 0) return out;
    while (std::isfinite(values[out.first])) ++out.first;
    out.first_value = values[out.first];
    return out;
}

Error non_finite_error(const std::string& where, const NonFinite& n, int width, std::size_t stride) {
    const std::uint64_t texel = n.first / stride, d = (n.first % stride) / 3, w = static_cast<std::uint64_t>(width);
    return Error(
        where, "finite radiance values",
        fmt::format("{} NaN/Inf values (first at texel ({}, {}), direction {}: {})", n.count, texel % w, texel / w, d, n.first_value));
}

void check_finite(const SurfaceLightField& slf, const std::string& where) {
    const NonFinite n = find_non_finite(slf.data(), slf.value_count());
    if (n.count > 0) throw non_finite_error(where, n, slf.width(), slf.texel_stride());
}

void write_slf_exr(const fs::path& path, const SurfaceLightField& slf, const SlfWriteOptions& options) {
    exr::init_threads();
    const size_t d_count = slf.direction_count();
    if (options.pixel_type == ExrPixelType::Half) {
        float peak = 0;
        for (size_t i = 0; i < slf.value_count(); ++i)
            if (std::isfinite(slf.data()[i])) peak = std::max(peak, std::abs(slf.data()[i]));
        if (peak > kHalfMax)
            throw Error(path.string(), "radiance representable as HALF (|value| <= 65504)",
                        fmt::format("a value of {}; write FLOAT instead", peak));
    }
    const int w = slf.width(), h = slf.height();
    const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1));
    std::vector<Imf::Header> headers;
    headers.reserve(d_count + 1);
    auto base_header = [&](const std::string& name) {
        Imf::Header header(window, window);
        header.setName(name);
        header.setType(Imf::SCANLINEIMAGE);
        header.compression() = exr::to_imf(options.compression);
        header.insert(kAttrFormat, Imf::StringAttribute(kFormatRaw));
        header.insert(kAttrVersion, Imf::IntAttribute(kSlfFormatVersion));
        return header;
    };
    {
        Imf::Header mask = base_header(kMaskPart);
        mask.channels().insert(kMaskChannel, Imf::Channel(Imf::UINT));
        mask.insert(kAttrDirectionSet, Imf::StringAttribute(slf.directions().name()));
        mask.insert(kAttrDirectionCount, Imf::IntAttribute(static_cast<int>(d_count)));
        mask.insert(kAttrAtlasSize, Imf::V2iAttribute(Imath::V2i(w, h)));
        exr::write_provenance(mask, slf.provenance());
        headers.push_back(std::move(mask));
    }
    const Imf::PixelType type = options.pixel_type == ExrPixelType::Half ? Imf::HALF : Imf::FLOAT;
    for (size_t d = 0; d < d_count; ++d) {
        Imf::Header view = base_header(view_part_name(d));
        for (const char* c : {"R", "G", "B"}) view.channels().insert(c, Imf::Channel(type));
        const Vec3f& dir = slf.directions().direction(d);
        view.insert(kAttrDirection, Imf::V3fAttribute(Imath::V3f(dir.x(), dir.y(), dir.z())));
        view.insert(kAttrDirectionIndex, Imf::IntAttribute(static_cast<int>(d)));
        view.insert(kAttrSolidAngle, Imf::FloatAttribute(slf.directions().solid_angle(d)));
        headers.push_back(std::move(view));
    }

    AtomicFile file(path);
    try {
        Imf::MultiPartOutputFile out(file.temp_path().c_str(), headers.data(), static_cast<int>(headers.size()));
        std::vector<std::uint32_t> mask(slf.texel_count());
        for (size_t t = 0; t < mask.size(); ++t) mask[t] = slf.valid(t) ? 1u : 0u;
        {
            Imf::OutputPart part(out, 0);
            Imf::FrameBuffer fb;
            fb.insert(kMaskChannel,
                      Imf::Slice(Imf::UINT, reinterpret_cast<char*>(mask.data()), sizeof(std::uint32_t), sizeof(std::uint32_t) * w));
            part.setFrameBuffer(fb);
            part.writePixels(h);
        }
        // FLOAT parts read the texel-major storage in place through strides; HALF parts are
        // converted one view at a time (OpenEXR converts types on input only).
        const size_t xs = slf.texel_stride() * sizeof(float);
        const size_t ys = xs * w;
        char* base = reinterpret_cast<char*>(const_cast<float*>(slf.data()));
        std::vector<Imath::half> view_half;
        if (type == Imf::HALF) view_half.resize(slf.texel_count() * 3);
        const char* names[3] = {"R", "G", "B"};
        for (size_t d = 0; d < d_count; ++d) {
            Imf::OutputPart part(out, static_cast<int>(d + 1));
            Imf::FrameBuffer fb;
            if (type == Imf::HALF) {
                parallel_for(slf.texel_count(), 16384, [&](size_t b, size_t e) {
                    for (size_t t = b; t < e; ++t)
                        for (int c = 0; c < 3; ++c) view_half[t * 3 + c] = Imath::half(slf.texel(t)[d * 3 + c]);
                });
                char* hb = reinterpret_cast<char*>(view_half.data());
                for (int c = 0; c < 3; ++c)
                    fb.insert(names[c],
                              Imf::Slice(Imf::HALF, hb + c * sizeof(Imath::half), 3 * sizeof(Imath::half), 3 * sizeof(Imath::half) * w));
            } else {
                for (int c = 0; c < 3; ++c) fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + (d * 3 + c) * sizeof(float), xs, ys));
            }
            part.setFrameBuffer(fb);
            part.writePixels(h);
        }
    } catch (const std::exception& e) {
        throw Error(path.string(), "a writable OpenEXR file", e.what());
    }
    file.commit();
}

namespace {

// Refuses to hold `held` of an SLF's hgt rows (w texels each, d_count directions as floats) beyond
// the memory limit.
void check_held_memory(const std::string& where, long long w, long long hgt, long long held, std::size_t d_count) {
    const std::uint64_t bytes = std::uint64_t(w) * std::uint64_t(held) * d_count * 3 * sizeof(float);
    const std::uint64_t limit = exr::physical_memory_bytes();
    if (bytes > limit)
        throw Error(where, fmt::format("an SLF within the memory limit ({} bytes, --max-memory)", limit),
                    held == hgt
                        ? fmt::format("{} x {} texels x {} directions = {} bytes", w, hgt, d_count, bytes)
                        : fmt::format("{} x {} texels (rows {} of {}) x {} directions = {} bytes", w, held, held, hgt, d_count, bytes));
}

// rows_held: the atlas rows the caller will hold (checked against the memory limit); -1: all.
SlfFileInfo parse_headers(const fs::path& path, Imf::MultiPartInputFile& in, long long rows_held = -1) {
    const std::string where = path.string();
    SlfFileInfo info;
    const int parts = in.parts();
    const Imf::Header& h0 = in.header(0);
    const auto* format = find_attr<Imf::StringAttribute>(h0, kAttrFormat);
    if (!format || format->value() != kFormatRaw)
        throw Error(where, fmt::format("a raw SLF (attribute {} = \"{}\" in part 0)", kAttrFormat, kFormatRaw),
                    format ? fmt::format("\"{}\"", format->value()) : std::string("no such attribute"));
    const auto* version = find_attr<Imf::IntAttribute>(h0, kAttrVersion);
    if (!version || version->value() < 1 || version->value() > kSlfFormatVersion)
        throw Error(where, fmt::format("{} between 1 and {}", kAttrVersion, kSlfFormatVersion),
                    version ? std::to_string(version->value()) : std::string("none"));
    info.version = version->value();
    if (!h0.hasName() || h0.name() != kMaskPart || !h0.channels().findChannel(kMaskChannel))
        throw Error(where, "part 0 named \"mask\" with a channel \"valid\"",
                    h0.hasName() ? fmt::format("part \"{}\"", h0.name()) : std::string("an unnamed part"));
    const auto* count = find_attr<Imf::IntAttribute>(h0, kAttrDirectionCount);
    const auto* set_name = find_attr<Imf::StringAttribute>(h0, kAttrDirectionSet);
    if (!count || !set_name) throw Error(where, fmt::format("attributes {} and {}", kAttrDirectionCount, kAttrDirectionSet), "missing");
    if (count->value() < 1 || static_cast<size_t>(count->value()) > kMaxDirections)
        throw Error(where, fmt::format("1 to {} directions", kMaxDirections), std::to_string(count->value()));
    const size_t d_count = static_cast<size_t>(count->value());
    if (static_cast<size_t>(parts) != d_count + 1)
        throw Error(where, fmt::format("{} parts (mask + {} views)", d_count + 1, d_count), fmt::format("{} parts", parts));
    const Imath::Box2i window = h0.dataWindow();
    const long long w = static_cast<long long>(window.max.x) - window.min.x + 1;
    const long long hgt = static_cast<long long>(window.max.y) - window.min.y + 1;
    if (w < 1 || hgt < 1 || w > kMaxAtlasSide || hgt > kMaxAtlasSide)
        throw Error(where, fmt::format("an atlas of 1 to {} texels a side", kMaxAtlasSide), fmt::format("{} x {}", w, hgt));
    info.width = static_cast<int>(w);
    info.height = static_cast<int>(hgt);
    const auto* atlas = find_attr<Imf::V2iAttribute>(h0, kAttrAtlasSize);
    if (!atlas || atlas->value().x != w || atlas->value().y != hgt)
        throw Error(where, fmt::format("attribute {} equal to the data window ({} x {})", kAttrAtlasSize, w, hgt),
                    atlas ? fmt::format("{} x {}", atlas->value().x, atlas->value().y) : std::string("no such attribute"));
    check_held_memory(where, w, hgt, rows_held < 0 ? hgt : std::min(rows_held, hgt), d_count);

    std::vector<Vec3f> dirs(d_count);
    std::vector<float> omega(d_count);
    std::optional<ExrPixelType> type;
    for (size_t d = 0; d < d_count; ++d) {
        const Imf::Header& h = in.header(static_cast<int>(d + 1));
        const std::string part = view_part_name(d);
        if (!h.hasName() || h.name() != part)
            throw Error(where, fmt::format("part {} named \"{}\"", d + 1, part),
                        h.hasName() ? fmt::format("\"{}\"", h.name()) : std::string("no name"));
        const auto* part_format = find_attr<Imf::StringAttribute>(h, kAttrFormat);
        if (!part_format || part_format->value() != kFormatRaw)
            throw Error(where, fmt::format("attribute {} = \"{}\" in part {}", kAttrFormat, kFormatRaw, part),
                        part_format ? fmt::format("\"{}\"", part_format->value()) : std::string("no such attribute"));
        const auto* index = find_attr<Imf::IntAttribute>(h, kAttrDirectionIndex);
        if (!index || index->value() != static_cast<int>(d))
            throw Error(where, fmt::format("attribute {} = {} in part {}", kAttrDirectionIndex, d, part),
                        index ? std::to_string(index->value()) : std::string("no such attribute"));
        if (h.hasType() && h.type() != Imf::SCANLINEIMAGE) throw Error(where, fmt::format("part {} a scanline image", part), h.type());
        if (h.dataWindow() != window)
            throw Error(
                where, fmt::format("part {} with the data window of the mask ({} x {})", part, w, hgt),
                fmt::format("{} x {}", h.dataWindow().max.x - h.dataWindow().min.x + 1, h.dataWindow().max.y - h.dataWindow().min.y + 1));
        for (const char* c : {"R", "G", "B"}) {
            const Imf::Channel* ch = h.channels().findChannel(c);
            if (!ch) throw Error(where, fmt::format("channels R, G, B in part {}", part), fmt::format("no channel {}", c));
            ExrPixelType t = pixel_type_of(path, ch, part + "." + c);
            if (ch->xSampling != 1 || ch->ySampling != 1)
                throw Error(where, fmt::format("full-resolution channel {}.{}", part, c), "subsampled");
            if (type && *type != t) throw Error(where, "one pixel type in every view part", "a mix of HALF and FLOAT");
            type = t;
        }
        const auto* dir = find_attr<Imf::V3fAttribute>(h, kAttrDirection);
        if (!dir) throw Error(where, fmt::format("attribute {} in part {}", kAttrDirection, part), "none");
        dirs[d] = Vec3f(dir->value().x, dir->value().y, dir->value().z);
        const auto* sa = find_attr<Imf::FloatAttribute>(h, kAttrSolidAngle);
        if (sa && !(std::isfinite(sa->value()) && sa->value() >= 0.0f))
            throw Error(where, fmt::format("attribute {} in part {} a finite solid angle >= 0", kAttrSolidAngle, part),
                        fmt::format("{}", sa->value()));
        omega[d] = sa ? sa->value() : 0.0f;
    }
    validate_directions(dirs, where);
    const std::string name = set_name->value();
    if (name.rfind("explicit", 0) == 0) {
        if (name != fmt::format("explicit:{}", d_count))
            throw Error(where, fmt::format("{} = \"explicit:{}\" ({} view parts)", kAttrDirectionSet, d_count, d_count),
                        fmt::format("\"{}\"", name));
        check_distinct_directions(dirs, where);
        info.directions = DirectionSet::from_directions(dirs);
    } else {
        info.directions = DirectionSet::parse(name, where);
        if (info.directions.size() != d_count)
            throw Error(where, fmt::format("{} directions for {}", info.directions.size(), name), std::to_string(d_count));
        for (size_t d = 0; d < d_count; ++d)
            if ((info.directions.direction(d) - dirs[d]).norm() > DirectionSet::kMatchChord)
                throw Error(where, fmt::format("direction {} of {} in part {}", d, name, view_part_name(d)),
                            fmt::format("[{}, {}, {}]", dirs[d].x(), dirs[d].y(), dirs[d].z()));
    }
    info.provenance = exr::read_provenance(h0, where);
    info.pixel_type = *type;
    info.compression = exr::compression_name(in.header(1).compression());
    std::error_code ec;
    info.file_bytes = fs::file_size(path, ec);
    return info;
}

}  // namespace

SlfFileInfo read_slf_exr_info(const fs::path& path) {
    exr::init_threads();
    return exr::guard_read(path, "a readable OpenEXR file", [&] {
        Imf::MultiPartInputFile in(path.c_str());
        return parse_headers(path, in);
    });
}

namespace {

// The atlas rows [first, last) to read, chosen from the headers and the whole validity mask.
using RowChooser = std::function<std::pair<int, int>(const SlfFileInfo&, const std::vector<std::uint8_t>&)>;

// The rows `choose` gives (clamped) into `out`: the whole atlas (band false: other rows zero) or
// an SLF of those rows only (band true; default-constructed when there are none). The mask is
// always read whole: into out's validity (band: its rows) and, if asked, into atlas_mask; the
// headers' information into `info` if asked. One pass over the headers.
SurfaceLightField read_rows(const fs::path& path, const RowChooser& choose, bool band, std::vector<std::uint8_t>* atlas_mask,
                            SlfFileInfo* info_out = nullptr, int* first_out = nullptr) {
    exr::init_threads();
    return exr::guard_read(path, "a readable OpenEXR file", [&] {
        Imf::MultiPartInputFile in(path.c_str());
        // A band's memory is checked once its rows are known.
        SlfFileInfo info = parse_headers(path, in, band ? 0 : -1);
        if (info_out) *info_out = info;
        const int w = info.width;
        const Imath::Box2i window = in.header(0).dataWindow();
        const std::ptrdiff_t origin = static_cast<std::ptrdiff_t>(window.min.y) * w + window.min.x;
        std::vector<std::uint8_t> valid(static_cast<std::size_t>(w) * static_cast<std::size_t>(info.height));
        {
            std::vector<std::uint32_t> mask(valid.size(), 0);
            Imf::InputPart part(in, 0);
            Imf::FrameBuffer fb;
            char* base = reinterpret_cast<char*>(mask.data() - origin);
            fb.insert(kMaskChannel, Imf::Slice(Imf::UINT, base, sizeof(std::uint32_t), sizeof(std::uint32_t) * w));
            part.setFrameBuffer(fb);
            part.readPixels(window.min.y, window.max.y);
            for (size_t t = 0; t < mask.size(); ++t) valid[t] = mask[t] != 0 ? 1 : 0;
        }
        // Rows [first, last) of the atlas.
        const auto [first_row, last_row] = choose(info, valid);
        const int first = std::clamp(first_row, 0, info.height);
        const int last = std::clamp(last_row, first, info.height);
        if (first_out) *first_out = first;
        if (band) check_held_memory(path.string(), w, info.height, last - first, info.directions.size());
        const int row0 = band ? first : 0;  // the atlas row of out's row 0
        const int out_rows = band ? last - first : info.height;
        SurfaceLightField out;
        if (out_rows > 0) {
            out = SurfaceLightField(info.width, out_rows, info.directions);
            out.set_provenance(info.provenance);
        }
        const std::size_t first_texel = static_cast<std::size_t>(row0) * static_cast<std::size_t>(w);
        for (size_t t = 0; t < out.texel_count(); ++t) out.set_valid(t, valid[first_texel + t] != 0);
        if (atlas_mask) *atlas_mask = std::move(valid);
        if (out_rows == 0) return out;
        // The views in bands of scanlines: every view part's band into its own contiguous RGB
        // buffer (OpenEXR's threads decode the band's chunks), then the band interleaved into
        // the texels, in parallel. Reading a part straight into the interleaved texels writes 12
        // bytes per texel stride (D x 12 bytes) apart, a cache line each: the paper-scale SLF
        // read in 3.27 s that way, 3.13 s in bands (medians of 5, interleaved).
        const size_t D = out.direction_count(), stride = out.texel_stride();
        size_t chunk = std::clamp<size_t>(kReadBandBytes / (size_t(w) * D * 3 * sizeof(float)), 1, kMaxReadBandRows);
        if (chunk >= 32) chunk -= chunk % 32;
        std::vector<float> planes(chunk * size_t(w) * 3 * D);
        std::vector<std::unique_ptr<Imf::InputPart>> parts;
        for (size_t d = 0; d < D; ++d) parts.push_back(std::make_unique<Imf::InputPart>(in, static_cast<int>(d + 1)));
        // In the data window's coordinates.
        for (int y0 = window.min.y + first; y0 < window.min.y + last; y0 += static_cast<int>(chunk)) {
            const int y1 = std::min(window.min.y + last - 1, y0 + static_cast<int>(chunk) - 1);
            const size_t rows = static_cast<size_t>(y1 - y0 + 1), texels = rows * size_t(w);
            for (size_t d = 0; d < D; ++d) {
                Imf::FrameBuffer fb;
                const char* names[3] = {"R", "G", "B"};
                float* plane = planes.data() + d * chunk * size_t(w) * 3;
                char* base = reinterpret_cast<char*>(plane) -
                             (static_cast<std::ptrdiff_t>(y0) * w + window.min.x) * static_cast<std::ptrdiff_t>(3 * sizeof(float));
                for (int c = 0; c < 3; ++c)
                    fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), 3 * sizeof(float), 3 * sizeof(float) * w));
                parts[d]->setFrameBuffer(fb);
                parts[d]->readPixels(y0, y1);
            }
            float* band_texels = out.texel(static_cast<size_t>(y0 - window.min.y - row0) * size_t(w));
            parallel_for(texels, 1024, [&](size_t t0, size_t t1) {
                for (size_t d = 0; d < D; ++d) {
                    const float* plane = planes.data() + d * chunk * size_t(w) * 3;
                    for (size_t t = t0; t < t1; ++t) std::copy_n(plane + t * 3, 3, band_texels + t * stride + d * 3);
                }
            });
        }
        return out;
    });
}

}  // namespace

SurfaceLightField read_slf_exr(const fs::path& path, const SlfReadOptions& options) {
    SurfaceLightField slf = read_rows(
        path,
        [&](const SlfFileInfo&, const std::vector<std::uint8_t>&) {
            return std::pair{options.first_row, options.last_row};
        },
        false, nullptr);
    if (!options.allow_non_finite) check_finite(slf, path.string());
    return slf;
}

SlfBand read_slf_exr_band(const fs::path& path, int first_row, int last_row) {
    return read_slf_exr_band(path, [&](const SlfFileInfo&, const std::vector<std::uint8_t>&) { return std::pair{first_row, last_row}; });
}

SlfBand read_slf_exr_band(const fs::path& path,
                          const std::function<std::pair<int, int>(const SlfFileInfo&, const std::vector<std::uint8_t>&)>& rows) {
    SlfBand out;
    out.slf = read_rows(path, rows, true, &out.atlas_mask, &out.info, &out.first_row);
    return out;
}

RgbaImage read_rgba_exr(const fs::path& path) {
    exr::init_threads();
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path.string(), "an existing image file", "no such file");
    return exr::guard_read(path, "a readable OpenEXR file", [&] {
        Imf::InputFile in(path.c_str());
        const Imf::Header& h = in.header();
        const Imath::Box2i window = h.dataWindow();
        const long long w = static_cast<long long>(window.max.x) - window.min.x + 1;
        const long long hgt = static_cast<long long>(window.max.y) - window.min.y + 1;
        if (w < 1 || hgt < 1 || w > kMaxAtlasSide || hgt > kMaxAtlasSide)
            throw Error(path.string(), fmt::format("an image of 1 to {} pixels a side", kMaxAtlasSide), fmt::format("{} x {}", w, hgt));
        const Imf::ChannelList& ch = h.channels();
        bool rgb = ch.findChannel("R") && ch.findChannel("G") && ch.findChannel("B");
        bool grey = ch.findChannel("Y") != nullptr;
        if (!rgb && !grey) {
            std::string found;
            for (auto it = ch.begin(); it != ch.end(); ++it) found += (found.empty() ? "" : ", ") + std::string(it.name());
            throw Error(path.string(), "channels R, G, B (or Y)", found.empty() ? "no channels" : "channels " + found);
        }
        const std::uint64_t bytes = std::uint64_t(w) * std::uint64_t(hgt) * 4 * sizeof(float);
        if (bytes > memory_limit_bytes())
            throw Error(path.string(), fmt::format("an image within the memory limit ({} bytes, --max-memory)", memory_limit_bytes()),
                        fmt::format("{} x {} pixels = {} bytes", w, hgt, bytes));
        RgbaImage img;
        img.width = static_cast<int>(w);
        img.height = static_cast<int>(hgt);
        img.has_alpha = ch.findChannel("A") != nullptr;
        img.rgba.assign(static_cast<size_t>(w) * hgt * 4, 0.0f);
        const size_t xs = 4 * sizeof(float), ys = xs * w;
        const std::ptrdiff_t origin = static_cast<std::ptrdiff_t>(window.min.y) * w + window.min.x;
        char* base = reinterpret_cast<char*>(img.rgba.data()) - origin * static_cast<std::ptrdiff_t>(xs);
        Imf::FrameBuffer fb;
        const char* names[3] = {"R", "G", "B"};
        if (rgb) {
            for (int c = 0; c < 3; ++c) fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys));
        } else {
            fb.insert("Y", Imf::Slice(Imf::FLOAT, base, xs, ys));
        }
        fb.insert("A", Imf::Slice(Imf::FLOAT, base + 3 * sizeof(float), xs, ys, 1, 1, 1.0));
        in.setFrameBuffer(fb);
        in.readPixels(window.min.y, window.max.y);
        if (!rgb)
            for (size_t p = 0; p < img.rgba.size(); p += 4) img.rgba[p + 1] = img.rgba[p + 2] = img.rgba[p];
        return img;
    });
}

void write_rgba_exr(const fs::path& path, const RgbaImage& image, ExrPixelType type, ExrCompression compression) {
    exr::init_threads();
    SLF_CHECK(image.width > 0 && image.height > 0 && image.rgba.size() == size_t(image.width) * image.height * 4);
    AtomicFile file(path);
    try {
        Imf::Header header(image.width, image.height);
        header.compression() = exr::to_imf(compression);
        const Imf::PixelType t = type == ExrPixelType::Half ? Imf::HALF : Imf::FLOAT;
        const char* names[4] = {"R", "G", "B", "A"};
        const int channels = image.has_alpha ? 4 : 3;
        for (int c = 0; c < channels; ++c) header.channels().insert(names[c], Imf::Channel(t));
        Imf::OutputFile out(file.temp_path().c_str(), header);
        Imf::FrameBuffer fb;
        std::vector<Imath::half> halves;
        if (t == Imf::HALF) {
            halves.resize(image.rgba.size());
            for (size_t i = 0; i < halves.size(); ++i) halves[i] = Imath::half(image.rgba[i]);
        }
        const size_t elem = t == Imf::HALF ? sizeof(Imath::half) : sizeof(float);
        char* base = t == Imf::HALF ? reinterpret_cast<char*>(halves.data())
                                    : reinterpret_cast<char*>(const_cast<float*>(image.rgba.data()));
        for (int c = 0; c < channels; ++c) fb.insert(names[c], Imf::Slice(t, base + c * elem, 4 * elem, 4 * elem * image.width));
        out.setFrameBuffer(fb);
        out.writePixels(image.height);
    } catch (const std::exception& e) {
        throw Error(path.string(), "a writable OpenEXR file", e.what());
    }
    file.commit();
}

}  // namespace slf

namespace slf::exr {

void init_threads() {
    static std::once_flag once;
    std::call_once(once, [] { Imf::setGlobalThreadCount(std::max(1, hardware_threads())); });
}

Imf::Compression to_imf(ExrCompression c) {
    switch (c) {
    case ExrCompression::None: return Imf::NO_COMPRESSION;
    case ExrCompression::Zip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::Piz: return Imf::PIZ_COMPRESSION;
    }
    return Imf::ZIP_COMPRESSION;
}

std::string compression_name(Imf::Compression c) {
    switch (c) {
    case Imf::NO_COMPRESSION: return "none";
    case Imf::RLE_COMPRESSION: return "rle";
    case Imf::ZIPS_COMPRESSION: return "zips";
    case Imf::ZIP_COMPRESSION: return "zip";
    case Imf::PIZ_COMPRESSION: return "piz";
    case Imf::PXR24_COMPRESSION: return "pxr24";
    case Imf::B44_COMPRESSION: return "b44";
    case Imf::B44A_COMPRESSION: return "b44a";
    case Imf::DWAA_COMPRESSION: return "dwaa";
    case Imf::DWAB_COMPRESSION: return "dwab";
    default: return "unknown";
    }
}

std::uint64_t physical_memory_bytes() { return memory_limit_bytes(); }

void check_input_file(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error(path.string(), "an existing file", "no such file");
    if (std::filesystem::is_directory(path, ec)) throw Error(path.string(), "a file", "a directory");
}

}  // namespace slf::exr
