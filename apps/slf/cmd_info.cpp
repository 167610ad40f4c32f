#include "command.h"

#include "slf/compress/slfc_io.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

namespace slf::app {

namespace {

std::string human_bytes(double b) {
    const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
    int u = 0;
    while (b >= 1024 && u < 4) b /= 1024, ++u;
    return fmt::format("{:.3g} {}", b, units[u]);
}

nlohmann::json vec_json(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json provenance_json(const Provenance& p) {
    nlohmann::json j = {{"kind", to_string(p.kind)}};
    auto str = [&](const char* key, const std::string& v) {
        if (!v.empty()) j[key] = v;
    };
    str("scene", p.scene);
    str("scene_hash", p.scene_hash);
    str("mesh_hash", p.mesh_hash);
    str("btf", p.btf);
    if (p.uv_scale > 0) j["uv_scale"] = p.uv_scale;
    str("source_directions", p.source_directions);
    str("tool", p.tool);
    return j;
}

bool is_slfc(const std::string& path) {
    const std::string e = std::filesystem::path(path).extension().string();
    return e == ".slfc" || e == ".SLFC";
}

// A .slfc: its layout from the headers and data (read_slfc validates it) and its provenance.
int info_slfc(const std::string& path, bool json) {
    const CompressedSlf c = read_slfc(path);
    std::error_code ec;
    const std::uint64_t bytes = std::filesystem::file_size(path, ec);
    if (json) {
        nlohmann::json levels = nlohmann::json::array();
        for (const auto& l : c.levels) levels.push_back({l.width, l.height});
        print(nlohmann::json({{"file", path},
                              {"format", "slf-compressed"},
                              {"method", to_string(c.method)},
                              {"width", c.atlas_width},
                              {"height", c.atlas_height},
                              {"direction_set", c.directions().name()},
                              {"clusters", c.clusters},
                              {"components", c.components},
                              {"weight_encoding", to_string(c.encoding)},
                              {"cluster_block", c.cluster_block},
                              {"bases", c.half_bases ? "half" : "float"},
                              {"levels", levels},
                              {"fit_relative_rms", c.fit_relative_rms},
                              {"payload_bytes", c.payload_bytes()},
                              {"gpu_bytes", c.payload_bytes()},
                              {"file_bytes", bytes},
                              {"file_encoding", slfc_is_zstd(path) ? "zstd" : "openexr"},
                              {"provenance", provenance_json(c.provenance)}})
                  .dump(2) +
              "\n");
        return 0;
    }
    std::string out;
    out += fmt::format("file:        {} (compressed SLF, {}, {} on disk{})\n", path, to_string(c.method), human_bytes(double(bytes)),
                       slfc_is_zstd(path) ? ", zstd" : "");
    out += fmt::format("bytes:       {} in the file, {} on the GPU (payload)\n", human_bytes(double(bytes)),
                       human_bytes(double(c.payload_bytes())));
    out += fmt::format("atlas:       {} x {} texels, {} levels\n", c.atlas_width, c.atlas_height, c.levels.size());
    out += fmt::format("directions:  {}\n", c.directions().name());
    out += fmt::format("fit:         {} clusters x {} components, weights {}, fit relative RMS {:.5f}{}{}\n", c.clusters, c.components,
                       to_string(c.encoding), c.fit_relative_rms,
                       c.cluster_block > 1 ? fmt::format(", one cluster per {0} x {0} block", c.cluster_block) : std::string(),
                       c.half_bases ? ", HALF bases" : "");
    out += fmt::format("provenance:  {}\n", describe(c.provenance));
    print(out);
    return 0;
}

}  // namespace

std::function<int()> setup_info(CLI::App& sub) {
    struct Options {
        std::string input;
        bool json = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("FILE", o->input, "Raw SLF (.exr) or compressed SLF (.slfc)")->required();
    sub.add_flag("--json", o->json, "Machine-readable summary on stdout");
    return [o] {
        if (is_slfc(o->input)) return info_slfc(o->input, o->json);
        SlfFileInfo info = read_slf_exr_info(o->input);
        SlfReadOptions ro;
        ro.allow_non_finite = true;  // reported, not refused
        SurfaceLightField slf = read_slf_exr(o->input, ro);
        SlfStats s = compute_stats(slf);
        const DirectionSet& set = slf.directions();
        if (o->json) {
            nlohmann::json j = {{"file", o->input},
                                {"format", "slf-raw"},
                                {"version", info.version},
                                {"width", slf.width()},
                                {"height", slf.height()},
                                {"texels", slf.texel_count()},
                                {"valid_texels", s.valid_texels},
                                {"direction_set", set.name()},
                                {"directions", set.size()},
                                {"directions_in_domain", set.domain_size()},
                                {"pixel_type", to_string(info.pixel_type)},
                                {"compression", info.compression},
                                {"file_bytes", info.file_bytes},
                                {"float_bytes", slf.raw_float_bytes()},
                                {"half_bytes", slf.raw_float_bytes() / 2},
                                {"min", vec_json(s.min)},
                                {"max", vec_json(s.max)},
                                {"mean", vec_json(s.mean)},
                                {"non_finite", s.non_finite},
                                {"provenance", provenance_json(info.provenance)}};
            print(j.dump(2) + "\n");
            return 0;
        }
        std::string out;
        out += fmt::format("file:        {} (raw SLF v{}, {} {}, {} on disk)\n", o->input, info.version, to_string(info.pixel_type),
                           info.compression, human_bytes(double(info.file_bytes)));
        out += fmt::format("atlas:       {} x {} texels, {} valid ({:.1f}%)\n", slf.width(), slf.height(), s.valid_texels,
                           100.0 * s.valid_texels / slf.texel_count());
        out += fmt::format("directions:  {} ({} directions, {} in the domain)\n", set.name(), set.size(), set.domain_size());
        out += fmt::format("radiance:    min ({:.4g}, {:.4g}, {:.4g})  max ({:.4g}, {:.4g}, {:.4g})  mean ({:.4g}, {:.4g}, {:.4g})\n",
                           s.min.x(), s.min.y(), s.min.z(), s.max.x(), s.max.y(), s.max.z(), s.mean.x(), s.mean.y(), s.mean.z());
        out += fmt::format("non-finite:  {}\n", s.non_finite);
        out += fmt::format("provenance:  {}\n", describe(info.provenance));
        out += fmt::format("raw size:    {} as float, {} as half\n", human_bytes(double(slf.raw_float_bytes())),
                           human_bytes(double(slf.raw_float_bytes()) / 2));
        print(out);
        return 0;
    };
}

}  // namespace slf::app
