#include "slf/material/btf_io.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/memory_limit.h"
#include "slf/slf/exr_util.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartInputFile.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <Imath/half.h>

#include <algorithm>
#include <cmath>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr const char* kAttrFormat = "btf:format";
constexpr const char* kAttrVersion = "btf:version";
constexpr const char* kAttrTileSize = "btf:tileSize";
constexpr const char* kAttrLightSet = "btf:lightSet";
constexpr const char* kAttrViewSet = "btf:viewSet";
constexpr const char* kAttrLightDirs = "btf:lightDirections";
constexpr const char* kAttrViewDirs = "btf:viewDirections";
constexpr const char* kAttrName = "btf:name";
constexpr const char* kAttrViewIndex = "btf:viewIndex";
constexpr const char* kAttrViewDir = "btf:viewDirection";
constexpr const char* kFormat = "slf-btf";
constexpr const char* kManifestPart = "btf";
constexpr float kDirectionMatch = 1e-3f;  // chord between a stored and a recomputed direction

std::vector<float> flatten(const DirectionSet& set) {
    std::vector<float> out;
    out.reserve(set.size() * 3);
    for (const auto& d : set.directions()) out.insert(out.end(), {d.x(), d.y(), d.z()});
    return out;
}

DirectionSet decode_set(const fs::path& path, const Imf::Header& h, const char* name_attr, const char* dirs_attr, const char* what) {
    const auto* name = h.findTypedAttribute<Imf::StringAttribute>(name_attr);
    const auto* dirs = h.findTypedAttribute<Imf::FloatVectorAttribute>(dirs_attr);
    if (!name || !dirs)
        throw Error(path.string(), fmt::format("attributes {} and {} ({} directions)", name_attr, dirs_attr, what), "missing attributes");
    const std::vector<float>& v = dirs->value();
    if (v.empty() || v.size() % 3 != 0 || v.size() / 3 > kMaxDirections)
        throw Error(path.string(), fmt::format("{} as 3 x D floats (1 <= D <= {})", dirs_attr, kMaxDirections),
                    fmt::format("{} floats", v.size()));
    std::vector<Vec3f> list(v.size() / 3);
    for (std::size_t i = 0; i < list.size(); ++i) list[i] = Vec3f(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    validate_directions(list, path.string() + " (" + dirs_attr + ")");
    const std::string& spelling = name->value();
    if (spelling.rfind("explicit", 0) == 0) {
        if (spelling != fmt::format("explicit:{}", list.size()))
            throw Error(path.string(),
                        fmt::format("{} = 'explicit:{}' ({} has {} directions)", name_attr, list.size(), dirs_attr, list.size()),
                        fmt::format("'{}'", spelling));
        check_distinct_directions(list, path.string() + " (" + dirs_attr + ")");
    } else {
        DirectionSet set = DirectionSet::parse(spelling, path.string() + " (" + name_attr + ")");
        bool same = set.size() == list.size();
        for (std::size_t i = 0; same && i < list.size(); ++i) same = (set.direction(i) - list[i].normalized()).norm() < kDirectionMatch;
        if (!same)
            throw Error(path.string(), fmt::format("{} directions matching the set '{}'", what, spelling),
                        fmt::format("{} different directions", list.size()));
        return set;
    }
    return DirectionSet::from_directions(std::move(list));
}

BtfFileInfo parse_headers(const fs::path& path, Imf::MultiPartInputFile& in) {
    BtfFileInfo info;
    if (in.parts() < 2) throw Error(path.string(), "a BTF file (manifest part and view parts)", fmt::format("{} parts", in.parts()));
    const Imf::Header& h = in.header(0);
    const auto* format = h.findTypedAttribute<Imf::StringAttribute>(kAttrFormat);
    if (!format || format->value() != kFormat)
        throw Error(path.string(), fmt::format("attribute {} = '{}' (a BTF file)", kAttrFormat, kFormat),
                    format ? fmt::format("'{}'", format->value()) : std::string("no such attribute (an SLF? use slf info)"));
    const auto* version = h.findTypedAttribute<Imf::IntAttribute>(kAttrVersion);
    if (!version || version->value() != kBtfFormatVersion)
        throw Error(path.string(), fmt::format("BTF format version {}", kBtfFormatVersion),
                    version ? std::to_string(version->value()) : std::string("none"));
    info.version = version->value();
    const auto* size = h.findTypedAttribute<Imf::V2iAttribute>(kAttrTileSize);
    if (!size || size->value().x <= 0 || size->value().y <= 0 || size->value().x > kMaxAtlasSide || size->value().y > kMaxAtlasSide)
        throw Error(path.string(), "a positive tile size", size ? fmt::format("{} x {}", size->value().x, size->value().y) : "none");
    info.width = size->value().x;
    info.height = size->value().y;
    info.lights = decode_set(path, h, kAttrLightSet, kAttrLightDirs, "light");
    info.views = decode_set(path, h, kAttrViewSet, kAttrViewDirs, "view");
    if (const auto* name = h.findTypedAttribute<Imf::StringAttribute>(kAttrName)) info.name = name->value();
    const std::uint64_t values = std::uint64_t(info.width) * info.height * info.lights.size() * info.views.size() * 3;
    if (values > kMaxBtfValues) throw Error(path.string(), fmt::format("at most {} values", kMaxBtfValues), fmt::format("{}", values));
    // The BTF and one view's image, both float.
    const std::uint64_t bytes = values * sizeof(float) + values / info.views.size() * sizeof(float);
    if (bytes > memory_limit_bytes())
        throw Error(path.string(), fmt::format("a BTF within the memory limit ({} bytes, --max-memory)", memory_limit_bytes()),
                    fmt::format("{} x {} texels x {} lights x {} views = {} bytes", info.width, info.height, info.lights.size(),
                                info.views.size(), bytes));
    if (static_cast<std::size_t>(in.parts()) != info.views.size() + 1)
        throw Error(path.string(), fmt::format("{} parts (manifest + one per view)", info.views.size() + 1),
                    fmt::format("{} parts", in.parts()));
    const Imath::Box2i expected(Imath::V2i(0, 0), Imath::V2i(info.width - 1, info.height * static_cast<int>(info.lights.size()) - 1));
    for (int p = 1; p < in.parts(); ++p) {
        const Imf::Header& vh = in.header(p);
        const auto* index = vh.findTypedAttribute<Imf::IntAttribute>(kAttrViewIndex);
        if (!index || index->value() != p - 1)
            throw Error(path.string(), fmt::format("attribute {} = {} in view part {}", kAttrViewIndex, p - 1, p),
                        index ? std::to_string(index->value()) : std::string("no such attribute"));
        const auto* view_dir = vh.findTypedAttribute<Imf::V3fAttribute>(kAttrViewDir);
        const Vec3f expected_dir = info.views.direction(static_cast<std::size_t>(p - 1));
        if (!view_dir ||
            !((Vec3f(view_dir->value().x, view_dir->value().y, view_dir->value().z) - expected_dir).norm() < kDirectionMatch))
            throw Error(path.string(),
                        fmt::format("attribute {} in view part {} equal to view direction {} [{}, {}, {}]", kAttrViewDir, p, p - 1,
                                    expected_dir.x(), expected_dir.y(), expected_dir.z()),
                        view_dir ? fmt::format("[{}, {}, {}]", view_dir->value().x, view_dir->value().y, view_dir->value().z)
                                 : std::string("no such attribute"));
        if (vh.dataWindow() != expected)
            throw Error(path.string(),
                        fmt::format("view part {} of {} x {} pixels (tile x lights)", p, info.width, info.height * info.lights.size()),
                        fmt::format("{} x {}", vh.dataWindow().max.x - vh.dataWindow().min.x + 1,
                                    vh.dataWindow().max.y - vh.dataWindow().min.y + 1));
        for (const char* c : {"R", "G", "B"}) {
            const Imf::Channel* ch = vh.channels().findChannel(c);
            if (!ch || (ch->type != Imf::HALF && ch->type != Imf::FLOAT))
                throw Error(path.string(), fmt::format("view part {} with HALF or FLOAT channel {}", p, c),
                            ch ? "type UINT" : "no such channel");
            if (p == 1 && std::string(c) == "R") info.pixel_type = ch->type == Imf::HALF ? ExrPixelType::Half : ExrPixelType::Float;
        }
    }
    info.compression = exr::compression_name(in.header(1).compression());
    return info;
}

}  // namespace

void write_btf_exr(const fs::path& path, const Btf& btf, const BtfWriteOptions& options) {
    const int w = btf.width(), hh = btf.height();
    const int l_count = static_cast<int>(btf.light_count());
    if (options.pixel_type == ExrPixelType::Half) {
        float peak = 0;
        for (std::size_t i = 0; i < btf.value_count(); ++i)
            if (std::isfinite(btf.data()[i])) peak = std::max(peak, std::abs(btf.data()[i]));
        if (peak > kHalfMax)
            throw Error(path.string(), "apparent BRDF values representable as HALF (<= 65504)",
                        fmt::format("a value of {}; write FLOAT instead", peak));
    }
    std::vector<Imf::Header> headers;
    const Imath::Box2i window(Imath::V2i(0, 0), Imath::V2i(w - 1, hh * l_count - 1));
    {
        // Every part of a multi-part file shares the display window.
        const Imath::Box2i one(Imath::V2i(0, 0), Imath::V2i(0, 0));
        Imf::Header h(window, one);
        h.setName(kManifestPart);
        h.setType(Imf::SCANLINEIMAGE);
        h.compression() = exr::to_imf(options.compression);
        h.channels().insert("unused", Imf::Channel(Imf::FLOAT));
        h.insert(kAttrFormat, Imf::StringAttribute(kFormat));
        h.insert(kAttrVersion, Imf::IntAttribute(kBtfFormatVersion));
        h.insert(kAttrTileSize, Imf::V2iAttribute(Imath::V2i(w, hh)));
        h.insert(kAttrLightSet, Imf::StringAttribute(btf.lights().name()));
        h.insert(kAttrViewSet, Imf::StringAttribute(btf.views().name()));
        h.insert(kAttrLightDirs, Imf::FloatVectorAttribute(flatten(btf.lights())));
        h.insert(kAttrViewDirs, Imf::FloatVectorAttribute(flatten(btf.views())));
        h.insert(kAttrName, Imf::StringAttribute(btf.name()));
        headers.push_back(std::move(h));
    }
    const Imf::PixelType type = options.pixel_type == ExrPixelType::Half ? Imf::HALF : Imf::FLOAT;
    for (std::size_t v = 0; v < btf.view_count(); ++v) {
        Imf::Header h(window, window);
        h.setName(fmt::format("view_{:03d}", v));
        h.setType(Imf::SCANLINEIMAGE);
        h.compression() = exr::to_imf(options.compression);
        for (const char* c : {"R", "G", "B"}) h.channels().insert(c, Imf::Channel(type));
        h.insert(kAttrFormat, Imf::StringAttribute(kFormat));
        h.insert(kAttrViewIndex, Imf::IntAttribute(static_cast<int>(v)));
        const Vec3f& d = btf.views().direction(v);
        h.insert(kAttrViewDir, Imf::V3fAttribute(Imath::V3f(d.x(), d.y(), d.z())));
        headers.push_back(std::move(h));
    }
    AtomicFile file(path);
    exr::guard(file.temp_path(), "a writable OpenEXR BTF file", [&] {
        Imf::MultiPartOutputFile out(file.temp_path().c_str(), headers.data(), static_cast<int>(headers.size()));
        {
            float zero[1] = {0};
            Imf::OutputPart part(out, 0);
            Imf::FrameBuffer fb;
            fb.insert("unused", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(zero), sizeof(float), sizeof(float)));
            part.setFrameBuffer(fb);
            part.writePixels(1);
        }
        // Row y = l * H + ty, column tx: value(s = ty * W + tx, l, v).
        std::vector<float> image(static_cast<std::size_t>(w) * hh * l_count * 3);
        std::vector<Imath::half> halves(type == Imf::HALF ? image.size() : 0);
        for (std::size_t v = 0; v < btf.view_count(); ++v) {
            for (int ty = 0; ty < hh; ++ty)
                for (int tx = 0; tx < w; ++tx) {
                    const float* src = btf.slice(static_cast<std::size_t>(ty) * w + tx, v);
                    for (int l = 0; l < l_count; ++l) {
                        float* dst = &image[((static_cast<std::size_t>(l) * hh + ty) * w + tx) * 3];
                        dst[0] = src[l * 3], dst[1] = src[l * 3 + 1], dst[2] = src[l * 3 + 2];
                    }
                }
            Imf::OutputPart part(out, static_cast<int>(v) + 1);
            Imf::FrameBuffer fb;
            const char* names[3] = {"R", "G", "B"};
            if (type == Imf::HALF) {
                // The writer does not convert pixel types: hand it HALF.
                for (std::size_t i = 0; i < image.size(); ++i) halves[i] = Imath::half(image[i]);
                for (int c = 0; c < 3; ++c)
                    fb.insert(names[c], Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data() + c), 3 * sizeof(Imath::half),
                                                   3 * sizeof(Imath::half) * w));
            } else {
                for (int c = 0; c < 3; ++c)
                    fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(image.data() + c), 3 * sizeof(float),
                                                   3 * sizeof(float) * w));
            }
            part.setFrameBuffer(fb);
            part.writePixels(hh * l_count);
        }
        return 0;
    });
    file.commit();
}

BtfFileInfo read_btf_info(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path.string(), "an existing BTF file", "no such file");
    return exr::guard_read(path, "a readable OpenEXR BTF file", [&] {
        Imf::MultiPartInputFile in(path.c_str());
        BtfFileInfo info = parse_headers(path, in);
        info.file_bytes = fs::file_size(path);
        return info;
    });
}

Btf read_btf_exr(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path.string(), "an existing BTF file", "no such file");
    return exr::guard_read(path, "a readable OpenEXR BTF file", [&] {
        Imf::MultiPartInputFile in(path.c_str());
        BtfFileInfo info = parse_headers(path, in);
        Btf btf(info.width, info.height, info.lights, info.views);
        btf.set_name(info.name);
        const int w = info.width, hh = info.height, l_count = static_cast<int>(info.lights.size());
        std::vector<float> image(static_cast<std::size_t>(w) * hh * l_count * 3);
        for (std::size_t v = 0; v < info.views.size(); ++v) {
            Imf::InputPart part(in, static_cast<int>(v) + 1);
            Imf::FrameBuffer fb;
            const char* names[3] = {"R", "G", "B"};
            for (int c = 0; c < 3; ++c)
                fb.insert(names[c],
                          Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(image.data() + c), 3 * sizeof(float), 3 * sizeof(float) * w));
            part.setFrameBuffer(fb);
            part.readPixels(0, hh * l_count - 1);
            for (int ty = 0; ty < hh; ++ty)
                for (int tx = 0; tx < w; ++tx) {
                    float* dst = btf.slice(static_cast<std::size_t>(ty) * w + tx, v);
                    for (int l = 0; l < l_count; ++l) {
                        const float* src = &image[((static_cast<std::size_t>(l) * hh + ty) * w + tx) * 3];
                        dst[l * 3] = src[0], dst[l * 3 + 1] = src[1], dst[l * 3 + 2] = src[2];
                    }
                }
        }
        check_btf_values(btf, path.string());
        return btf;
    });
}

}  // namespace slf
