#include "slf/generate/projection_cache.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>
#include <sstream>

namespace slf {

namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'S', 'L', 'F', 'P', 'R', 'O', 'J', '1'};

nlohmann::json source_stamp(const fs::path& source) {
    std::error_code ec;
    const auto bytes = fs::file_size(source, ec);
    const auto mtime = fs::last_write_time(source, ec).time_since_epoch().count();
    return {{"source_bytes", static_cast<std::uint64_t>(bytes)}, {"source_mtime", static_cast<std::int64_t>(mtime)}};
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
    const std::string header = h.dump();
    std::string bytes(kMagic, sizeof kMagic);
    const auto n = static_cast<std::uint32_t>(header.size());
    bytes.append(reinterpret_cast<const char*>(&n), 4);
    bytes += header;
    bytes.append(reinterpret_cast<const char*>(li.mask.data()), li.mask.size());
    bytes.append(reinterpret_cast<const char*>(li.dense.data()), li.dense.size() * sizeof(float));
    ensure_parent_directory(path);
    write_file_atomic(path, bytes);
}

std::optional<ProjectedIncoming> read_projection_cache(const fs::path& path, const fs::path& source, const BasisSpec& basis) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    char magic[8] = {};
    std::uint32_t n = 0;
    in.read(magic, 8);
    in.read(reinterpret_cast<char*>(&n), 4);
    if (!in || std::memcmp(magic, kMagic, 8) != 0 || n > (1u << 20))
        throw Error(path.string(), "a projection cache (SLFPROJ1)", "another file; delete it");
    std::string header(n, '\0');
    in.read(header.data(), n);
    nlohmann::json h = nlohmann::json::parse(header, nullptr, false);
    if (h.is_discarded()) throw Error(path.string(), "a JSON cache header", "unreadable header; delete the file");
    const nlohmann::json stamp = source_stamp(source);
    if (h.value("basis", "") != basis.name() || h.value("source_bytes", std::uint64_t(0)) != stamp["source_bytes"].get<std::uint64_t>() ||
        h.value("source_mtime", std::int64_t(0)) != stamp["source_mtime"].get<std::int64_t>())
        return std::nullopt;
    ProjectedIncoming li;
    li.basis = basis;
    li.width = h.value("width", 0);
    li.height = h.value("height", 0);
    li.directions = DirectionSet::parse(h.value("directions", ""), path.string());
    li.dense_size = h.value("dense_size", std::size_t(0));
    if (li.width <= 0 || li.height <= 0 || li.dense_size == 0)
        throw Error(path.string(), "a projection cache with a positive size", "zero sizes; delete the file");
    li.mask.resize(li.texel_count());
    li.dense.resize(li.texel_count() * 3 * li.dense_size);
    in.read(reinterpret_cast<char*>(li.mask.data()), static_cast<std::streamsize>(li.mask.size()));
    in.read(reinterpret_cast<char*>(li.dense.data()), static_cast<std::streamsize>(li.dense.size() * sizeof(float)));
    if (!in) throw Error(path.string(), "a complete projection cache", "a truncated file; delete it");
    return li;
}

}  // namespace slf
