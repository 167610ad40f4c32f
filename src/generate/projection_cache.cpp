#include "slf/generate/projection_cache.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string_view>

namespace slf {

std::filesystem::path default_projection_cache_path(const std::filesystem::path& li, const BasisSpec& basis) {
    return li.parent_path() / kCacheFolder / portable_file_name(li.filename().string() + "." + basis.name() + ".proj");
}

std::filesystem::path default_btf_projection_cache_path(const std::filesystem::path& btf, const BasisSpec& basis,
                                                        const DirectionSet& incoming) {
    return btf.parent_path() / kCacheFolder /
           portable_file_name(btf.filename().string() + "." + basis.name() + "." + incoming.name() + ".proj");
}

namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'S', 'L', 'F', 'P', 'R', 'O', 'J', '1'};
constexpr char kBtfMagic[8] = {'S', 'L', 'F', 'P', 'B', 'T', 'F', '1'};
// Refused before allocating: a cache header claiming more transfer values than this.
constexpr std::uint64_t kMaxCachedTransferValues = kMaxTransferBytes / sizeof(float);

nlohmann::json source_stamp(const fs::path& source) {
    std::error_code ec;
    const auto bytes = fs::file_size(source, ec);
    const auto mtime = fs::last_write_time(source, ec).time_since_epoch().count();
    return {{"source_bytes", static_cast<std::uint64_t>(bytes)}, {"source_mtime", static_cast<std::int64_t>(mtime)}};
}

// Typed header fields: a missing or mistyped one is a corrupt cache (slf::Error), never a JSON
// library exception.
std::string header_string(const nlohmann::json& h, const char* key, const fs::path& path) {
    const auto it = h.find(key);
    if (it == h.end() || !it->is_string())
        throw Error(path.string(), fmt::format("a cache header with a string '{}'", key), "none; delete the file");
    return it->get<std::string>();
}
std::uint64_t header_uint(const nlohmann::json& h, const char* key, const fs::path& path, std::uint64_t max) {
    const auto it = h.find(key);
    if (it == h.end() || !it->is_number_unsigned() || it->get<std::uint64_t>() > max)
        throw Error(path.string(), fmt::format("a cache header with '{}' from 0 to {}", key, max),
                    it == h.end() ? std::string("none; delete the file") : it->dump() + "; delete the file");
    return it->get<std::uint64_t>();
}

// True when the header's source stamp matches the source file as it is now.
bool same_source(const nlohmann::json& h, const fs::path& source) {
    const nlohmann::json stamp = source_stamp(source);
    const auto bytes = h.find("source_bytes"), mtime = h.find("source_mtime");
    return bytes != h.end() && mtime != h.end() && bytes->is_number_integer() && mtime->is_number_integer() &&
           *bytes == stamp["source_bytes"] && *mtime == stamp["source_mtime"];
}

// The payload bytes after the header: what the file can hold, checked before allocating.
std::uint64_t payload_bytes(std::ifstream& in, const fs::path& path) {
    std::error_code ec;
    const std::uint64_t size = fs::file_size(path, ec);
    const auto pos = in.tellg();
    if (ec || pos < 0 || static_cast<std::uint64_t>(pos) > size)
        throw Error(path.string(), "a readable cache file", "an unreadable one; delete it");
    return size - static_cast<std::uint64_t>(pos);
}

// The coefficients per channel a basis has over `incoming` (as generator.cpp's projection).
std::uint64_t expected_dense_size(const BasisSpec& basis, const DirectionSet& incoming) {
    switch (basis.kind) {
    case BasisKind::SphericalHarmonics: return static_cast<std::uint64_t>(basis.order) * basis.order;
    case BasisKind::Lights: return basis.lights.size();
    default: return incoming.size();
    }
}

// A cache file: 8 magic bytes, u32 header length, the JSON header, then the payload.
void write_cache(const fs::path& path, const char (&magic)[8], const nlohmann::json& h, std::initializer_list<std::string_view> payload) {
    const std::string header = h.dump();
    std::string bytes(magic, sizeof magic);
    const auto n = static_cast<std::uint32_t>(header.size());
    bytes.append(reinterpret_cast<const char*>(&n), 4);
    bytes += header;
    for (std::string_view part : payload) bytes.append(part);
    ensure_parent_directory(path);
    write_file_atomic(path, bytes);
}

// Reads the magic and the JSON header, leaving `in` at the payload; nothing when there is no file.
std::optional<nlohmann::json> read_cache_header(std::ifstream& in, const fs::path& path, const char (&magic)[8], const char* what) {
    if (!in) return std::nullopt;
    char found[8] = {};
    std::uint32_t n = 0;
    in.read(found, 8);
    in.read(reinterpret_cast<char*>(&n), 4);
    if (!in || std::memcmp(found, magic, 8) != 0 || n > (1u << 20)) throw Error(path.string(), what, "another file; delete it");
    std::string header(n, '\0');
    in.read(header.data(), n);
    nlohmann::json h = nlohmann::json::parse(header, nullptr, false);
    if (!in || h.is_discarded() || !h.is_object())
        throw Error(path.string(), "a JSON object as cache header", "unreadable header; delete the file");
    return h;
}
}  // namespace

void write_projection_cache(const fs::path& path, const ProjectedIncoming& li, const fs::path& source) {
    SLF_CHECK(!li.sparse(), "only dense projections are cached");
    nlohmann::json h = source_stamp(source);
    h["basis"] = li.basis.name();
    h["width"] = li.width;
    h["height"] = li.height;
    h["directions"] = li.directions.name();
    h["dense_size"] = li.dense_size;
    write_cache(path, kMagic, h,
                {{reinterpret_cast<const char*>(li.mask.data()), li.mask.size()},
                 {reinterpret_cast<const char*>(li.dense.data()), li.dense.size() * sizeof(float)}});
}

std::optional<ProjectedIncoming> read_projection_cache(const fs::path& path, const fs::path& source, const BasisSpec& basis) {
    std::ifstream in(path, std::ios::binary);
    const auto h = read_cache_header(in, path, kMagic, "a projection cache (SLFPROJ1)");
    if (!h || !h->contains("basis") || (*h)["basis"] != basis.name() || !same_source(*h, source)) return std::nullopt;
    ProjectedIncoming li;
    li.basis = basis;
    li.width = static_cast<int>(header_uint(*h, "width", path, kMaxAtlasSide));
    li.height = static_cast<int>(header_uint(*h, "height", path, kMaxAtlasSide));
    li.directions = DirectionSet::parse(header_string(*h, "directions", path), path.string());
    li.dense_size = header_uint(*h, "dense_size", path, kMaxDirections);
    if (li.width <= 0 || li.height <= 0 || li.dense_size == 0)
        throw Error(path.string(), "a projection cache with a positive size", "zero sizes; delete the file");
    if (li.dense_size != expected_dense_size(basis, li.directions))
        throw Error(path.string(),
                    fmt::format("{} coefficients per channel ({} over {})", expected_dense_size(basis, li.directions), basis.name(),
                                li.directions.name()),
                    fmt::format("{}; delete the file", li.dense_size));
    // Sizes are bounded above (32768^2 x 65536 x 3 x 4 < 2^64), so the products cannot overflow.
    const std::uint64_t texels = li.texel_count();
    const std::uint64_t bytes = texels + texels * 3 * li.dense_size * sizeof(float);
    const std::uint64_t held = payload_bytes(in, path);
    if (bytes != held)
        throw Error(path.string(),
                    fmt::format("a projection cache of {} payload bytes ({} x {} texels, {} coefficients)", bytes, li.width, li.height,
                                li.dense_size),
                    fmt::format("{} bytes; delete the file", held));
    li.mask.resize(li.texel_count());
    li.dense.resize(li.texel_count() * 3 * li.dense_size);
    in.read(reinterpret_cast<char*>(li.mask.data()), static_cast<std::streamsize>(li.mask.size()));
    in.read(reinterpret_cast<char*>(li.dense.data()), static_cast<std::streamsize>(li.dense.size() * sizeof(float)));
    if (!in) throw Error(path.string(), "a complete projection cache", "a truncated file; delete it");
    return li;
}

void write_btf_projection_cache(const fs::path& path, const ProjectedBtf& btf, const fs::path& source) {
    nlohmann::json h = source_stamp(source);
    h["basis"] = btf.basis.name();
    h["width"] = btf.width;
    h["height"] = btf.height;
    h["incoming"] = btf.incoming.name();
    h["views"] = btf.views.name();
    h["dense_size"] = btf.dense_size;
    write_cache(path, kBtfMagic, h, {{reinterpret_cast<const char*>(btf.transfer.data()), btf.transfer.size() * sizeof(float)}});
}

std::optional<ProjectedBtf> read_btf_projection_cache(const fs::path& path, const fs::path& source, const BasisSpec& basis,
                                                      const DirectionSet& incoming, const DirectionSet& views) {
    std::ifstream in(path, std::ios::binary);
    const auto header = read_cache_header(in, path, kBtfMagic, "a BTF projection cache (SLFPBTF1)");
    if (!header) return std::nullopt;
    const nlohmann::json& h = *header;
    ProjectedBtf b;
    b.basis = basis;
    if (b.basis.kind == BasisKind::Wavelet) b.basis.coefficients = 0;  // as project_btf stores it
    auto field_is = [&](const char* key, const std::string& value) { return h.contains(key) && h[key] == value; };
    if (!field_is("basis", b.basis.name()) || !field_is("incoming", incoming.name()) || !field_is("views", views.name()) ||
        !same_source(h, source))
        return std::nullopt;
    b.width = static_cast<int>(header_uint(h, "width", path, kMaxAtlasSide));
    b.height = static_cast<int>(header_uint(h, "height", path, kMaxAtlasSide));
    b.incoming = incoming;
    b.views = views;
    b.dense_size = header_uint(h, "dense_size", path, kMaxDirections);
    const std::uint64_t count = std::uint64_t(b.texel_count()) * 3 * views.size() * b.dense_size;
    if (b.width <= 0 || b.height <= 0 || b.dense_size == 0 || count > kMaxCachedTransferValues)
        throw Error(path.string(), "a BTF projection cache with positive sizes within limits",
                    fmt::format("{} x {} texels, {} coefficients; delete the file", b.width, b.height, b.dense_size));
    if (b.basis.kind != BasisKind::Lights && b.dense_size != expected_dense_size(b.basis, incoming))
        throw Error(path.string(),
                    fmt::format("{} coefficients per channel ({} over {})", expected_dense_size(b.basis, incoming), b.basis.name(),
                                incoming.name()),
                    fmt::format("{}; delete the file", b.dense_size));
    const std::uint64_t held = payload_bytes(in, path);
    if (count * sizeof(float) != held)
        throw Error(path.string(),
                    fmt::format("a BTF projection cache of {} payload bytes ({} x {} texels, {} views, {} coefficients)",
                                count * sizeof(float), b.width, b.height, views.size(), b.dense_size),
                    fmt::format("{} bytes; delete the file", held));
    b.transfer.resize(count);
    in.read(reinterpret_cast<char*>(b.transfer.data()), static_cast<std::streamsize>(count * sizeof(float)));
    if (!in) throw Error(path.string(), "a complete BTF projection cache", "a truncated file; delete it");
    return b;
}

}  // namespace slf
