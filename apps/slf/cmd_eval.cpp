// slf eval REFERENCE INPUT: INPUT (a .slfc, or a raw SLF .exr -- e.g. a generated SLF against the
// path-traced reference) against REFERENCE (a raw SLF, or a .slfc: its level-0 reconstruction)
// over valid texels and in-disk directions. When the direction sets differ, REFERENCE is
// resampled to INPUT's directions.
#include "command.h"

#include "slf/compress/metrics.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>

namespace slf::app {

std::function<int()> setup_eval(CLI::App& sub) {
    struct Options {
        std::string reference, input, heatmap;
        bool json = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("REFERENCE", o->reference, "SLF to compare against: raw (.exr) or compressed (.slfc, its level 0)")->required();
    sub.add_option("INPUT", o->input, "Compressed (.slfc) or raw (.exr) SLF")->required();
    sub.add_flag("--json", o->json, "Machine-readable metrics on stdout");
    sub.add_option("--heatmap", o->heatmap, "Write per-view error heat maps (PNG) into this folder");
    return [o] {
        const bool raw_input = std::filesystem::path(o->input).extension() == ".exr";
        std::optional<CompressedSlf> c;
        std::optional<SurfaceLightField> actual;
        if (raw_input) actual = read_slf_exr(o->input);
        else c = read_slfc(o->input);
        const DirectionSet& dirs = raw_input ? actual->directions() : c->directions();
        const int width = raw_input ? actual->width() : c->atlas_width, height = raw_input ? actual->height() : c->atlas_height;
        const bool raw_reference = std::filesystem::path(o->reference).extension() != ".slfc";
        std::optional<SlfFileInfo> info;
        if (raw_reference) info = read_slf_exr_info(o->reference);
        SurfaceLightField ref = raw_reference ? read_slf_exr(o->reference) : read_slfc(o->reference).decompress(0);
        const std::string ref_dirs = ref.directions().name();
        const bool same_dirs = ref.directions() == dirs;
        if (!same_dirs) ref = ref.resampled(dirs);
        if (ref.width() != width || ref.height() != height)
            throw Error(o->reference, fmt::format("an atlas of {} x {} texels (as {})", width, height, o->input),
                        fmt::format("{} x {}", ref.width(), ref.height()));
        Metrics m = raw_input ? compute_metrics(ref, *actual) : compute_metrics(ref, *c);
        std::error_code ec;
        m.file_bytes = std::filesystem::file_size(o->input, ec);
        // The reference as ZIP HALF: its own size when it is one, else measured by writing it.
        if (info && same_dirs && info->pixel_type == ExrPixelType::Half && info->compression == "zip")
            m.zip_half_bytes = info->file_bytes;
        else if (!raw_input) m.zip_half_bytes = zip_half_exr_bytes(ref);
        std::vector<std::filesystem::path> maps;
        if (!o->heatmap.empty()) {
            if (raw_input) throw Error("--heatmap", "a compressed INPUT (.slfc)", o->input);
            maps = write_error_heat_maps(ref, *c, o->heatmap);
        }
        if (o->json) {
            nlohmann::json j = {{"reference", o->reference},
                                {"input", o->input},
                                {"values", m.values},
                                {"relative_rms", m.relative_rms},
                                {"relative_rms_solid_angle", m.relative_rms_solid_angle},
                                {"rmse", m.rmse},
                                {"psnr_db", m.psnr_db},
                                {"psnr_peak", m.peak},
                                {"max_error", m.max_error},
                                {"file_bytes", m.file_bytes}};
            if (!raw_input) {
                j["raw_half_bytes"] = m.raw_half_bytes;
                j["zip_half_bytes"] = m.zip_half_bytes;
                j["ratio_raw_half"] = m.ratio_raw_half();
                j["ratio_zip_half"] = m.ratio_zip_half();
                j["compressed"] = o->input;
                j["method"] = to_string(c->method);
                j["clusters"] = c->clusters;
                j["components"] = c->components;
                j["weight_encoding"] = to_string(c->encoding);
                j["payload_bytes"] = m.payload_bytes;
                j["heat_maps"] = maps.size();
            }
            if (!same_dirs) j["reference_resampled_to"] = dirs.name();
            print(j.dump(2) + "\n");
            return 0;
        }
        std::string out;
        if (raw_input) out += fmt::format("input:           {} (raw, {} x {}, {})\n", o->input, width, height, dirs.name());
        else
            out += fmt::format("compressed:      {} ({} {} x {}, {} weights)\n", o->input, to_string(c->method), c->clusters,
                               c->components, to_string(c->encoding));
        if (!same_dirs) out += fmt::format("reference:       resampled from {} to {}\n", ref_dirs, dirs.name());
        out += fmt::format("relative RMS:    {:.6f} (every direction weighs the same)\n", m.relative_rms);
        out += fmt::format("  solid angle:   {:.6f} (directions weighted by their solid angle)\n", m.relative_rms_solid_angle);
        out += fmt::format("PSNR:            {:.2f} dB (peak = 99.9th percentile = {:.4g})\n", m.psnr_db, m.peak);
        out += fmt::format("max error:       {:.4g} (RMSE {:.4g})\n", m.max_error, m.rmse);
        if (raw_input) {
            out += fmt::format("bytes:           {} file\n", m.file_bytes);
        } else {
            out += fmt::format("bytes:           {} file, {} payload\n", m.file_bytes, m.payload_bytes);
            out += fmt::format("vs raw HALF:     {} bytes, 1:{:.1f}\n", m.raw_half_bytes, m.ratio_raw_half());
            out += fmt::format("vs ZIP HALF EXR: {} bytes, 1:{:.1f}\n", m.zip_half_bytes, m.ratio_zip_half());
        }
        if (!maps.empty()) out += fmt::format("heat maps:       {} PNGs in {}\n", maps.size(), o->heatmap);
        print(out);
        return 0;
    };
}

}  // namespace slf::app
