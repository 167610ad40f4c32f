#include "slf/compress/slfc_io.h"

#include "slf/compress/block_clusters.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/zstd_frame.h"
#include "slf/slf/exr_util.h"

#include <Imath/half.h>
#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartInputFile.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStdIO.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr const char* kAttrFormat = "slfc:format";
constexpr const char* kAttrVersion = "slfc:version";
constexpr const char* kAttrMethod = "slfc:method";
constexpr const char* kAttrClusters = "slfc:clusters";
constexpr const char* kAttrComponents = "slfc:components";
constexpr const char* kAttrDirectionSet = "slfc:directionSet";
constexpr const char* kAttrAtlasSize = "slfc:atlasSize";
constexpr const char* kAttrLevels = "slfc:levels";
constexpr const char* kAttrEncoding = "slfc:weightEncoding";
constexpr const char* kAttrSeed = "slfc:seed";
constexpr const char* kAttrIterations = "slfc:iterations";
constexpr const char* kAttrFitError = "slfc:fitRelativeRms";
constexpr const char* kAttrLevel = "slfc:level";
constexpr const char* kAttrChecksum = "slfc:checksum";
constexpr const char* kAttrClusterBlock = "slfc:clusterBlock";
constexpr const char* kFormat = "slf-compressed";
constexpr const char* kBasesPart = "bases";
constexpr const char* kRangesPart = "ranges";

std::string level_part_name(std::size_t l) { return fmt::format("level_{:02d}", l); }
std::string blocks_part_name(std::size_t l) { return fmt::format("blocks_{:02d}", l); }
std::string block_channel(int i) { return fmt::format("b{}", i); }
// Block encodings: one pixel per 4 x 4 block, its bytes as little-endian 32-bit words.
int block_words(WeightEncoding e) { return block_channels(e) * 2; }
// The version a file needs: 3 for cluster blocks or HALF bases, 2 for block-compressed weights
// (the blocks parts), else 1.
int slfc_version_of(const CompressedSlf& s) {
    if (s.cluster_block > 1 || s.half_bases) return 3;
    return is_block_encoding(s.encoding) ? 2 : 1;
}
std::string weight_channel(int k) { return fmt::format("w{:02d}", k); }

// FNV-1a (64 bit) over the payload in a fixed order: bases, ranges, then per level the cluster
// indices (uint32), valid flags (uint8) and weight codes (uint16), little-endian as in memory.
struct Fnv1a64 {
    std::uint64_t h = 0xcbf29ce484222325ull;
    void add(const void* p, std::size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ull;
    }
    template <class T>
    void add(const std::vector<T>& v) {
        add(v.data(), v.size() * sizeof(T));
    }
};

std::string payload_checksum(const CompressedSlf& s) {
    Fnv1a64 f;
    f.add(s.bases);
    f.add(s.range_lo);
    f.add(s.range_hi);
    for (const auto& l : s.levels) {
        f.add(l.cluster);
        f.add(l.valid);
        f.add(l.weights);
    }
    return fmt::format("fnv1a64:{:016x}", f.h);
}

Imath::Box2i window_of(int w, int h) { return Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1)); }

template <class T>
const T& require_attr(const fs::path& path, const Imf::Header& h, const char* name, const std::string& part) {
    const T* a = h.findTypedAttribute<T>(name);
    if (!a) throw Error(path.string(), fmt::format("attribute {} in part {}", name, part), "none (or of another type)");
    return *a;
}

void require_channel(const fs::path& path, const Imf::Header& h, const std::string& part, const std::string& name, Imf::PixelType type) {
    const Imf::Channel* ch = h.channels().findChannel(name);
    const char* tn = type == Imf::UINT ? "UINT" : type == Imf::HALF ? "HALF" : "FLOAT";
    if (!ch) throw Error(path.string(), fmt::format("channel {} ({}) in part {}", name, tn, part), "no such channel");
    if (ch->type != type)
        throw Error(path.string(), fmt::format("channel {}.{} of type {}", part, name, tn),
                    ch->type == Imf::UINT   ? "UINT"
                    : ch->type == Imf::HALF ? "HALF"
                                            : "FLOAT");
    if (ch->xSampling != 1 || ch->ySampling != 1)
        throw Error(path.string(), fmt::format("full-resolution channel {}.{}", part, name), "subsampled");
}

void require_part(const fs::path& path, const Imf::Header& h, int index, const std::string& name, int w, int hgt) {
    if (!h.hasName() || h.name() != name)
        throw Error(path.string(), fmt::format("part {} named \"{}\"", index, name),
                    h.hasName() ? fmt::format("\"{}\"", h.name()) : std::string("no name"));
    if (h.hasType() && h.type() != Imf::SCANLINEIMAGE)
        throw Error(path.string(), fmt::format("part {} a scanline image", name), h.type());
    const Imath::Box2i dw = h.dataWindow();
    if (dw != window_of(w, hgt))
        throw Error(path.string(), fmt::format("part {} with data window (0, 0)-({}, {})", name, w - 1, hgt - 1),
                    fmt::format("({}, {})-({}, {})", dw.min.x, dw.min.y, dw.max.x, dw.max.y));
}

}  // namespace

void write_slfc(const fs::path& path, const CompressedSlf& s, const SlfcWriteOptions& options) {
    s.validate("write_slfc");
    const int N = s.map_side, K = s.components;
    const int layers = static_cast<int>(s.layer_count());
    const bool ranged = s.encoding != WeightEncoding::Half && K > 0;
    // In a zstd frame the parts of integer codes (UINT level parts of the quantised and block
    // encodings, blocks parts) are stored raw: zstd packs them better than ZIP does. Parts of
    // floating-point values (bases, ranges, HALF weights) keep their compression: OpenEXR's ZIP
    // reorders their bytes first, which zstd over raw values does not (bench/block_weights.cpp).
    const Imf::Compression comp = exr::to_imf(options.compression);
    const Imf::Compression int_comp = options.zstd_level > 0 ? Imf::NO_COMPRESSION : comp;
    // Multi-part files share one display window: the level-0 atlas.
    const Imath::Box2i display = window_of(s.atlas_width, s.atlas_height);
    std::vector<Imf::Header> headers;
    {
        Imf::Header h(display, window_of(N, N * layers));
        h.setName(kBasesPart);
        h.setType(Imf::SCANLINEIMAGE);
        h.compression() = comp;
        for (const char* c : {"R", "G", "B"}) h.channels().insert(c, Imf::Channel(s.half_bases ? Imf::HALF : Imf::FLOAT));
        h.insert(kAttrFormat, Imf::StringAttribute(kFormat));
        h.insert(kAttrVersion, Imf::IntAttribute(slfc_version_of(s)));
        if (s.cluster_block > 1) h.insert(kAttrClusterBlock, Imf::IntAttribute(s.cluster_block));
        h.insert(kAttrMethod, Imf::StringAttribute(to_string(s.method)));
        h.insert(kAttrClusters, Imf::IntAttribute(s.clusters));
        h.insert(kAttrComponents, Imf::IntAttribute(K));
        h.insert(kAttrDirectionSet, Imf::StringAttribute(s.directions().name()));
        h.insert(kAttrAtlasSize, Imf::V2iAttribute(Imath::V2i(s.atlas_width, s.atlas_height)));
        h.insert(kAttrLevels, Imf::IntAttribute(static_cast<int>(s.levels.size())));
        h.insert(kAttrEncoding, Imf::StringAttribute(to_string(s.encoding)));
        h.insert(kAttrSeed, Imf::StringAttribute(std::to_string(s.seed)));
        h.insert(kAttrIterations, Imf::IntAttribute(s.iterations));
        h.insert(kAttrFitError, Imf::DoubleAttribute(s.fit_relative_rms));
        h.insert(kAttrChecksum, Imf::StringAttribute(payload_checksum(s)));
        exr::write_provenance(h, s.provenance);
        headers.push_back(std::move(h));
    }
    if (ranged) {
        Imf::Header h(display, window_of(K, s.clusters));
        h.setName(kRangesPart);
        h.setType(Imf::SCANLINEIMAGE);
        h.compression() = comp;
        for (const char* c : {"lo", "hi"}) h.channels().insert(c, Imf::Channel(Imf::FLOAT));
        headers.push_back(std::move(h));
    }
    const Imf::PixelType wtype = s.encoding == WeightEncoding::Half ? Imf::HALF : Imf::UINT;
    const bool blocks = is_block_encoding(s.encoding);
    const int block_layer_count = block_layers(s.encoding, K);
    for (std::size_t l = 0; l < s.levels.size(); ++l) {
        const CompressedLevel& lv = s.levels[l];
        Imf::Header h(display, window_of(lv.width, lv.height));
        h.setName(level_part_name(l));
        h.setType(Imf::SCANLINEIMAGE);
        h.compression() = s.encoding == WeightEncoding::Half ? comp : int_comp;
        h.channels().insert("cluster", Imf::Channel(Imf::UINT));
        h.channels().insert("valid", Imf::Channel(Imf::UINT));
        if (!blocks)
            for (int k = 0; k < K; ++k) h.channels().insert(weight_channel(k), Imf::Channel(wtype));
        h.insert(kAttrLevel, Imf::IntAttribute(static_cast<int>(l)));
        headers.push_back(std::move(h));
    }
    if (blocks)
        for (std::size_t l = 0; l < s.levels.size(); ++l) {
            const CompressedLevel& lv = s.levels[l];
            Imf::Header h(display, window_of((lv.width + 3) / 4, (lv.height + 3) / 4 * block_layer_count));
            h.setName(blocks_part_name(l));
            h.setType(Imf::SCANLINEIMAGE);
            h.compression() = int_comp;
            for (int i = 0; i < block_words(s.encoding); ++i) h.channels().insert(block_channel(i), Imf::Channel(Imf::UINT));
            h.insert(kAttrLevel, Imf::IntAttribute(static_cast<int>(l)));
            headers.push_back(std::move(h));
        }

    AtomicFile file(path);
    std::optional<Imf::StdOSStream> memory;
    if (options.zstd_level > 0) memory.emplace();
    try {
        std::unique_ptr<Imf::MultiPartOutputFile> out_file =
            memory
                ? std::make_unique<Imf::MultiPartOutputFile>(*memory, headers.data(), static_cast<int>(headers.size()))
                : std::make_unique<Imf::MultiPartOutputFile>(file.temp_path().c_str(), headers.data(), static_cast<int>(headers.size()));
        Imf::MultiPartOutputFile& out = *out_file;
        int part_index = 0;
        {
            Imf::OutputPart part(out, part_index++);
            Imf::FrameBuffer fb;
            // HALF bases: OpenEXR writes a channel from a slice of its own type.
            std::vector<Imath::half> half_bases;
            if (s.half_bases) half_bases.assign(s.bases.begin(), s.bases.end());
            const std::size_t value = s.half_bases ? sizeof(Imath::half) : sizeof(float);
            char* base = s.half_bases ? reinterpret_cast<char*>(half_bases.data())
                                      : reinterpret_cast<char*>(const_cast<float*>(s.bases.data()));
            const char* names[3] = {"R", "G", "B"};
            for (int c = 0; c < 3; ++c)
                fb.insert(names[c], Imf::Slice(s.half_bases ? Imf::HALF : Imf::FLOAT, base + c * value, 3 * value,
                                               3 * value * static_cast<std::size_t>(N)));
            part.setFrameBuffer(fb);
            part.writePixels(N * layers);
        }
        if (ranged) {
            Imf::OutputPart part(out, part_index++);
            Imf::FrameBuffer fb;
            fb.insert("lo", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(s.range_lo.data())), sizeof(float),
                                       sizeof(float) * static_cast<std::size_t>(K)));
            fb.insert("hi", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(s.range_hi.data())), sizeof(float),
                                       sizeof(float) * static_cast<std::size_t>(K)));
            part.setFrameBuffer(fb);
            part.writePixels(s.clusters);
        }
        for (const CompressedLevel& lv : s.levels) {
            Imf::OutputPart part(out, part_index++);
            const std::size_t n = lv.texel_count(), w = static_cast<std::size_t>(lv.width);
            std::vector<std::uint32_t> valid(lv.valid.begin(), lv.valid.end());
            std::vector<std::uint32_t> codes;
            if (wtype == Imf::UINT) codes.assign(lv.weights.begin(), lv.weights.end());
            Imf::FrameBuffer fb;
            fb.insert("cluster", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(const_cast<std::uint32_t*>(lv.cluster.data())),
                                            sizeof(std::uint32_t), sizeof(std::uint32_t) * w));
            fb.insert("valid",
                      Imf::Slice(Imf::UINT, reinterpret_cast<char*>(valid.data()), sizeof(std::uint32_t), sizeof(std::uint32_t) * w));
            const std::size_t Ks = static_cast<std::size_t>(K);
            for (int k = 0; k < K; ++k) {
                if (wtype == Imf::UINT)
                    fb.insert(weight_channel(k), Imf::Slice(Imf::UINT, reinterpret_cast<char*>(codes.data() + k),
                                                            sizeof(std::uint32_t) * Ks, sizeof(std::uint32_t) * Ks * w));
                else
                    fb.insert(weight_channel(k),
                              Imf::Slice(Imf::HALF, reinterpret_cast<char*>(const_cast<std::uint16_t*>(lv.weights.data() + k)),
                                         sizeof(std::uint16_t) * Ks, sizeof(std::uint16_t) * Ks * w));
            }
            (void)n;
            part.setFrameBuffer(fb);
            part.writePixels(lv.height);
        }
        if (blocks)
            for (const CompressedLevel& lv : s.levels) {
                Imf::OutputPart part(out, part_index++);
                const int words = block_words(s.encoding);
                const std::size_t bx = static_cast<std::size_t>((lv.width + 3) / 4);
                // The blocks' bytes as little-endian words (the slices read them as uint32).
                std::vector<std::uint32_t> w(lv.blocks.size() / 4);
                for (std::size_t i = 0; i < w.size(); ++i)
                    w[i] = static_cast<std::uint32_t>(lv.blocks[4 * i]) | static_cast<std::uint32_t>(lv.blocks[4 * i + 1]) << 8 |
                           static_cast<std::uint32_t>(lv.blocks[4 * i + 2]) << 16 |
                           static_cast<std::uint32_t>(lv.blocks[4 * i + 3]) << 24;
                Imf::FrameBuffer fb;
                for (int i = 0; i < words; ++i)
                    fb.insert(block_channel(i), Imf::Slice(Imf::UINT, reinterpret_cast<char*>(w.data() + i),
                                                           sizeof(std::uint32_t) * words, sizeof(std::uint32_t) * words * bx));
                part.setFrameBuffer(fb);
                part.writePixels(static_cast<int>(w.size() / (words * bx)));
            }
    } catch (const std::exception& e) {
        throw Error(path.string(), "a writable OpenEXR file", e.what());
    }
    if (memory) {
        const std::string frame = zstd_compress(memory->str(), options.zstd_level);
        std::ofstream f(file.temp_path(), std::ios::binary | std::ios::trunc);
        f.write(frame.data(), static_cast<std::streamsize>(frame.size()));
        f.close();
        if (!f) throw Error(path.string(), "a writable file", "a write error");
    }
    file.commit();
}

namespace {

// What part 0's attributes say of a .slfc's layout, checked (before anything is allocated)
// against the limits and the memory.
struct SlfcLayout {
    int N = 0, K = 0, level_count = 0;
    int version = 1;
    bool ranged = false;   // weights quantised with per-cluster ranges: a ranges part
    long long layers = 0;  // bases atlas layers: clusters x (K + 1)
    Imath::V2i atlas{0, 0};
};

// The attributes of part 0 into `out` (method, clusters, components, map side, encoding, seed,
// iterations, fit error, provenance) and the layout they give.
SlfcLayout read_slfc_attributes(const fs::path& path, const Imf::Header& h0, CompressedSlf& out) {
    const std::string where = path.string();
    const auto* format = h0.findTypedAttribute<Imf::StringAttribute>(kAttrFormat);
    if (!format || format->value() != kFormat)
        throw Error(where, fmt::format("a compressed SLF (attribute {} = \"{}\" in part 0)", kAttrFormat, kFormat),
                    format ? fmt::format("\"{}\"", format->value()) : std::string("no such attribute"));
    const int version = require_attr<Imf::IntAttribute>(path, h0, kAttrVersion, kBasesPart).value();
    if (version < 1 || version > kSlfcFormatVersion)
        throw Error(where, fmt::format("{} between 1 and {}", kAttrVersion, kSlfcFormatVersion), std::to_string(version));
    out.method = parse_compression_method(require_attr<Imf::StringAttribute>(path, h0, kAttrMethod, kBasesPart).value(), where);
    out.clusters = require_attr<Imf::IntAttribute>(path, h0, kAttrClusters, kBasesPart).value();
    out.components = require_attr<Imf::IntAttribute>(path, h0, kAttrComponents, kBasesPart).value();
    const DirectionSet dirs = DirectionSet::parse(require_attr<Imf::StringAttribute>(path, h0, kAttrDirectionSet, kBasesPart).value(),
                                                  where);
    if (dirs.kind() != DirectionSetKind::Parabolic || dirs.parameter() < 1 || dirs.parameter() > 64)
        throw Error(where, fmt::format("{} parabolic:N with N from 1 to 64", kAttrDirectionSet), dirs.name());
    out.map_side = dirs.parameter();
    const Imath::V2i atlas = require_attr<Imf::V2iAttribute>(path, h0, kAttrAtlasSize, kBasesPart).value();
    const int level_count = require_attr<Imf::IntAttribute>(path, h0, kAttrLevels, kBasesPart).value();
    out.encoding = parse_weight_encoding(require_attr<Imf::StringAttribute>(path, h0, kAttrEncoding, kBasesPart).value(), where);
    if (const auto* seed = h0.findTypedAttribute<Imf::StringAttribute>(kAttrSeed)) {
        try {
            out.seed = std::stoull(seed->value());
        } catch (const std::exception&) {
            throw Error(where, fmt::format("{} a decimal integer", kAttrSeed), fmt::format("\"{}\"", seed->value()));
        }
    }
    if (const auto* it = h0.findTypedAttribute<Imf::IntAttribute>(kAttrIterations)) out.iterations = it->value();
    if (const auto* fe = h0.findTypedAttribute<Imf::DoubleAttribute>(kAttrFitError)) out.fit_relative_rms = fe->value();
    out.provenance = exr::read_provenance(h0, where);
    if (const auto* cb = h0.findTypedAttribute<Imf::IntAttribute>(kAttrClusterBlock)) {
        if (version < 3)
            throw Error(where, fmt::format("{} 3 or later with {}", kAttrVersion, kAttrClusterBlock), std::to_string(version));
        out.cluster_block = cb->value();
        if (out.cluster_block != 1 && out.cluster_block != kClusterBlockSide)
            throw Error(where, fmt::format("{} 1 or {}", kAttrClusterBlock, kClusterBlockSide), std::to_string(out.cluster_block));
    }
    if (const Imf::Channel* r = h0.channels().findChannel("R"); r && r->type == Imf::HALF) {
        if (version < 3) throw Error(where, fmt::format("{} 3 or later with HALF bases", kAttrVersion), std::to_string(version));
        out.half_bases = true;
    }

    SlfcLayout layout;
    layout.version = version;
    layout.atlas = atlas;
    layout.level_count = level_count;
    return layout;
}

// The sizes of the layout: within the limits, the part count, the memory they need.
void check_slfc_sizes(const fs::path& path, int parts, CompressedSlf& out, SlfcLayout& lay) {
    const std::string where = path.string();
    const Imath::V2i atlas = lay.atlas;
    const int level_count = lay.level_count;
    const int N = out.map_side;
    if (out.clusters < 1 || out.clusters > kMaxClusters)
        throw Error(where, fmt::format("{} from 1 to {}", kAttrClusters, kMaxClusters), std::to_string(out.clusters));
    if (out.components < 0 || out.components > N * N * 3)
        throw Error(where, fmt::format("{} from 0 to {}", kAttrComponents, N * N * 3), std::to_string(out.components));
    if (atlas.x < 1 || atlas.y < 1 || atlas.x > kMaxAtlasSide || atlas.y > kMaxAtlasSide)
        throw Error(where, fmt::format("{} of 1 to {} texels a side", kAttrAtlasSize, kMaxAtlasSide),
                    fmt::format("{} x {}", atlas.x, atlas.y));
    out.atlas_width = atlas.x, out.atlas_height = atlas.y;
    const int chain = full_mip_chain(atlas.x, atlas.y);
    if (level_count < 1 || level_count > chain)
        throw Error(where, fmt::format("{} from 1 to {} for a {} x {} atlas", kAttrLevels, chain, atlas.x, atlas.y),
                    std::to_string(level_count));
    const int K = out.components;
    const bool ranged = out.encoding != WeightEncoding::Half && K > 0;
    const bool blocks = is_block_encoding(out.encoding);
    if (blocks && lay.version < 2)
        throw Error(where, fmt::format("{} 2 or later for {} weights", kAttrVersion, to_string(out.encoding)),
                    std::to_string(lay.version));
    const int expected_parts = 1 + (ranged ? 1 : 0) + level_count * (blocks ? 2 : 1);
    if (parts != expected_parts)
        throw Error(where,
                    fmt::format("{} parts (bases{}, {} levels{})", expected_parts, ranged ? ", ranges" : "", level_count,
                                blocks ? fmt::format(", {} blocks parts", level_count) : std::string()),
                    fmt::format("{} parts", parts));
    const long long layers = static_cast<long long>(out.clusters) * (K + 1);
    if (layers * N > (1ll << 30)) throw Error(where, "a bases atlas below 2^30 rows", std::to_string(layers * N));
    std::uint64_t bytes = static_cast<std::uint64_t>(layers) * N * N * 3 * sizeof(float);
    {
        int w = atlas.x, h = atlas.y;
        for (int l = 0; l < level_count; ++l) {
            bytes += static_cast<std::uint64_t>(w) * h * (4 + 1 + 2 * static_cast<std::uint64_t>(K) + 4 * static_cast<std::uint64_t>(K));
            w = (w + 1) / 2, h = (h + 1) / 2;
        }
    }
    if (bytes > exr::physical_memory_bytes())
        throw Error(where, fmt::format("a compressed SLF that fits in memory ({} bytes)", exr::physical_memory_bytes()),
                    fmt::format("{} bytes", bytes));
    lay.N = N, lay.K = K, lay.ranged = ranged, lay.layers = layers;
}

// Every part's header: names, sizes and channels as the layout says.
void check_slfc_parts(const fs::path& path, Imf::MultiPartInputFile& in, const CompressedSlf& out, const SlfcLayout& lay) {
    const Imf::Header& h0 = in.header(0);
    const int N = lay.N, K = lay.K, level_count = lay.level_count;
    const bool ranged = lay.ranged;
    const long long layers = lay.layers;
    const Imath::V2i atlas = lay.atlas;
    require_part(path, h0, 0, kBasesPart, N, static_cast<int>(layers * N));
    for (const char* c : {"R", "G", "B"}) require_channel(path, h0, kBasesPart, c, out.half_bases ? Imf::HALF : Imf::FLOAT);
    int part_index = 1;
    if (ranged) {
        const Imf::Header& h = in.header(part_index);
        require_part(path, h, part_index, kRangesPart, K, out.clusters);
        require_channel(path, h, kRangesPart, "lo", Imf::FLOAT);
        require_channel(path, h, kRangesPart, "hi", Imf::FLOAT);
        ++part_index;
    }
    const Imf::PixelType wtype = out.encoding == WeightEncoding::Half ? Imf::HALF : Imf::UINT;
    {
        int w = atlas.x, hh = atlas.y;
        for (int l = 0; l < level_count; ++l) {
            const Imf::Header& h = in.header(part_index + l);
            const std::string name = level_part_name(static_cast<std::size_t>(l));
            require_part(path, h, part_index + l, name, w, hh);
            require_channel(path, h, name, "cluster", Imf::UINT);
            require_channel(path, h, name, "valid", Imf::UINT);
            if (!is_block_encoding(out.encoding))
                for (int k = 0; k < K; ++k) require_channel(path, h, name, weight_channel(k), wtype);
            w = (w + 1) / 2, hh = (hh + 1) / 2;
        }
    }
    if (is_block_encoding(out.encoding)) {
        const int layers_b = block_layers(out.encoding, K);
        int w = atlas.x, hh = atlas.y;
        for (int l = 0; l < level_count; ++l) {
            const int index = part_index + level_count + l;
            const Imf::Header& h = in.header(index);
            const std::string name = blocks_part_name(static_cast<std::size_t>(l));
            require_part(path, h, index, name, (w + 3) / 4, (hh + 3) / 4 * layers_b);
            for (int i = 0; i < block_words(out.encoding); ++i) require_channel(path, h, name, block_channel(i), Imf::UINT);
            w = (w + 1) / 2, hh = (hh + 1) / 2;
        }
    }
}

// The bases (part 0) and the ranges (part 1, quantised weights) into `out`.
void read_slfc_bases_and_ranges(Imf::MultiPartInputFile& in, CompressedSlf& out, const SlfcLayout& lay) {
    const int N = lay.N, K = lay.K;
    const bool ranged = lay.ranged;
    const long long layers = lay.layers;
    out.bases.assign(static_cast<std::size_t>(layers) * N * N * 3, 0.0f);
    {
        Imf::InputPart part(in, 0);
        Imf::FrameBuffer fb;
        char* base = reinterpret_cast<char*>(out.bases.data());
        const char* names[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c)
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), 3 * sizeof(float),
                                           3 * sizeof(float) * static_cast<std::size_t>(N)));
        part.setFrameBuffer(fb);
        part.readPixels(0, static_cast<int>(layers * N) - 1);
    }
    if (ranged) {
        const std::size_t nr = static_cast<std::size_t>(out.clusters) * K;
        out.range_lo.assign(nr, 0.0f);
        out.range_hi.assign(nr, 0.0f);
        Imf::InputPart part(in, 1);
        Imf::FrameBuffer fb;
        fb.insert("lo", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(out.range_lo.data()), sizeof(float),
                                   sizeof(float) * static_cast<std::size_t>(K)));
        fb.insert("hi", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(out.range_hi.data()), sizeof(float),
                                   sizeof(float) * static_cast<std::size_t>(K)));
        part.setFrameBuffer(fb);
        part.readPixels(0, out.clusters - 1);
    }
}

// The levels (the parts after the bases and ranges): cluster, valid flag and weights per texel.
void read_slfc_levels(const fs::path& path, Imf::MultiPartInputFile& in, CompressedSlf& out, const SlfcLayout& lay) {
    const std::string where = path.string();
    const int K = lay.K, level_count = lay.level_count;
    const int part_index = lay.ranged ? 2 : 1;
    const Imf::PixelType wtype = out.encoding == WeightEncoding::Half ? Imf::HALF : Imf::UINT;
    int w = lay.atlas.x, hh = lay.atlas.y;
    const std::size_t Ks = static_cast<std::size_t>(K);
    const std::uint32_t max_code = weight_code_bits(out.encoding) == 8 ? 255u : 65535u;
    const bool blocks = is_block_encoding(out.encoding);
    for (int l = 0; l < level_count; ++l) {
        CompressedLevel lv;
        lv.width = w, lv.height = hh;
        const std::size_t n = lv.texel_count(), ws = static_cast<std::size_t>(w);
        lv.cluster.assign(n, 0);
        std::vector<std::uint32_t> valid(n, 0), codes;
        lv.weights.assign(n * Ks, 0);
        if (wtype == Imf::UINT && !blocks) codes.assign(n * Ks, 0);
        Imf::InputPart part(in, part_index + l);
        Imf::FrameBuffer fb;
        fb.insert("cluster",
                  Imf::Slice(Imf::UINT, reinterpret_cast<char*>(lv.cluster.data()), sizeof(std::uint32_t), sizeof(std::uint32_t) * ws));
        fb.insert("valid",
                  Imf::Slice(Imf::UINT, reinterpret_cast<char*>(valid.data()), sizeof(std::uint32_t), sizeof(std::uint32_t) * ws));
        for (int k = 0; k < K && !blocks; ++k) {
            if (wtype == Imf::UINT)
                fb.insert(weight_channel(k), Imf::Slice(Imf::UINT, reinterpret_cast<char*>(codes.data() + k), sizeof(std::uint32_t) * Ks,
                                                        sizeof(std::uint32_t) * Ks * ws));
            else
                fb.insert(weight_channel(k), Imf::Slice(Imf::HALF, reinterpret_cast<char*>(lv.weights.data() + k),
                                                        sizeof(std::uint16_t) * Ks, sizeof(std::uint16_t) * Ks * ws));
        }
        part.setFrameBuffer(fb);
        part.readPixels(0, hh - 1);
        lv.valid.resize(n);
        for (std::size_t t = 0; t < n; ++t) {
            if (valid[t] > 1)
                throw Error(where, fmt::format("valid flags 0 or 1 in {}", level_part_name(static_cast<std::size_t>(l))),
                            fmt::format("{} at texel ({}, {})", valid[t], t % ws, t / ws));
            lv.valid[t] = static_cast<std::uint8_t>(valid[t]);
        }
        for (std::size_t i = 0; i < codes.size(); ++i) {
            if (codes[i] > max_code)
                throw Error(where,
                            fmt::format("{} weight codes of at most {} in {}", to_string(out.encoding), max_code,
                                        level_part_name(static_cast<std::size_t>(l))),
                            std::to_string(codes[i]));
            lv.weights[i] = static_cast<std::uint16_t>(codes[i]);
        }
        out.levels.push_back(std::move(lv));
        w = (w + 1) / 2, hh = (hh + 1) / 2;
    }
    if (!blocks) return;
    // The blocks parts: each level's blocks, then its codes decoded from them.
    const int words = block_words(out.encoding);
    for (int l = 0; l < level_count; ++l) {
        CompressedLevel& lv = out.levels[static_cast<std::size_t>(l)];
        const std::size_t bx = static_cast<std::size_t>((lv.width + 3) / 4);
        const std::size_t bytes = level_block_bytes(lv, out.encoding, K);
        std::vector<std::uint32_t> wv(bytes / 4, 0);
        Imf::InputPart part(in, part_index + level_count + l);
        Imf::FrameBuffer fb;
        for (int i = 0; i < words; ++i)
            fb.insert(block_channel(i), Imf::Slice(Imf::UINT, reinterpret_cast<char*>(wv.data() + i), sizeof(std::uint32_t) * words,
                                                   sizeof(std::uint32_t) * words * bx));
        part.setFrameBuffer(fb);
        part.readPixels(0, static_cast<int>(wv.size() / (words * bx)) - 1);
        lv.blocks.resize(bytes);
        for (std::size_t i = 0; i < wv.size(); ++i)
            for (int b = 0; b < 4; ++b) lv.blocks[4 * i + static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(wv[i] >> (8 * b));
        decode_level_blocks(lv, out.encoding, K);
    }
}

}  // namespace

namespace {

// A .slfc as OpenEXR reads it: the file itself, or the content of its zstd frame in memory.
struct SlfcSource {
    fs::path path;
    std::optional<std::string> content;  // a zstd frame's content
    std::unique_ptr<Imf::StdISStream> stream;

    std::unique_ptr<Imf::MultiPartInputFile> open() {
        if (!content) return std::make_unique<Imf::MultiPartInputFile>(path.c_str());
        stream = std::make_unique<Imf::StdISStream>();
        stream->str(*content);
        return std::make_unique<Imf::MultiPartInputFile>(*stream);
    }
};

SlfcSource open_slfc_source(const fs::path& path) {
    SlfcSource src;
    src.path = path;
    exr::check_input_file(path);
    std::ifstream f(path, std::ios::binary);
    char magic[4] = {};
    f.read(magic, 4);
    if (f.gcount() == 4 && is_zstd_frame(std::string_view(magic, 4))) {
        f.seekg(0);
        const std::string frame((std::istreambuf_iterator<char>(f)), {});
        src.content = zstd_decompress(frame, path.string(), exr::physical_memory_bytes());
        exr::scan_exr_header_bytes(*src.content, path.string());
    } else {
        exr::scan_exr_headers(path);
    }
    return src;
}

}  // namespace

bool slfc_is_zstd(const fs::path& path) {
    std::ifstream f(path, std::ios::binary);
    char magic[4] = {};
    f.read(magic, 4);
    return f.gcount() == 4 && is_zstd_frame(std::string_view(magic, 4));
}

CompressedSlf read_slfc(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(path.string(), "an existing file", "no such file");
    if (fs::is_directory(path, ec)) throw Error(path.string(), "a file", "a directory");
    const std::string where = path.string();
    SlfcSource source = open_slfc_source(path);
    CompressedSlf s = exr::guard(path, "a readable .slfc (OpenEXR) file", [&] {
        const std::unique_ptr<Imf::MultiPartInputFile> file = source.open();
        Imf::MultiPartInputFile& in = *file;
        CompressedSlf out;
        SlfcLayout layout = read_slfc_attributes(path, in.header(0), out);
        check_slfc_sizes(path, in.parts(), out, layout);
        check_slfc_parts(path, in, out, layout);
        read_slfc_bases_and_ranges(in, out, layout);
        read_slfc_levels(path, in, out, layout);
        return out;
    });
    s.validate(where);
    const std::string sum = exr::guard(path, "a readable .slfc (OpenEXR) file", [&] {
        const std::unique_ptr<Imf::MultiPartInputFile> file = source.open();
        const auto* a = file->header(0).findTypedAttribute<Imf::StringAttribute>(kAttrChecksum);
        return a ? a->value() : std::string();
    });
    if (!sum.empty() && sum != payload_checksum(s))
        throw Error(where, fmt::format("pixel data matching {} {}", kAttrChecksum, sum),
                    fmt::format("{}: the file is corrupt", payload_checksum(s)));
    return s;
}

}  // namespace slf
