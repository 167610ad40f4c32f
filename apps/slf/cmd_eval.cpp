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
    sub.add_option("REFERENCE", o->reference, "Raw SLF the compressed one came from (.exr)")->required();
    sub.add_option("INPUT", o->input, "Compressed SLF (.slfc)")->required();
    sub.add_flag("--json", o->json, "Machine-readable metrics on stdout");
    sub.add_option("--heatmap", o->heatmap, "Write per-view error heat maps (PNG) into this folder");
    return [o] {
        CompressedSlf c = read_slfc(o->input);
        SlfFileInfo info = read_slf_exr_info(o->reference);
        SurfaceLightField ref = read_slf_exr(o->reference);
        const bool same_dirs = ref.directions() == c.directions();
        if (!same_dirs) ref = ref.resampled(c.directions());
        if (ref.width() != c.atlas_width || ref.height() != c.atlas_height)
            throw Error(o->reference, fmt::format("an atlas of {} x {} texels (as {})", c.atlas_width, c.atlas_height, o->input),
                        fmt::format("{} x {}", ref.width(), ref.height()));
        Metrics m = compute_metrics(ref, c);
        std::error_code ec;
        m.file_bytes = std::filesystem::file_size(o->input, ec);
        // The reference as ZIP HALF: its own size when it is one, else measured by writing it.
        if (same_dirs && info.pixel_type == ExrPixelType::Half && info.compression == "zip") m.zip_half_bytes = info.file_bytes;
        else m.zip_half_bytes = zip_half_exr_bytes(ref);
        std::vector<std::filesystem::path> maps;
        if (!o->heatmap.empty()) maps = write_error_heat_maps(ref, c, o->heatmap);
        if (o->json) {
            nlohmann::json j = {{"reference", o->reference},
                                {"compressed", o->input},
                                {"method", to_string(c.method)},
                                {"clusters", c.clusters},
                                {"components", c.components},
                                {"weight_encoding", to_string(c.encoding)},
                                {"values", m.values},
                                {"relative_rms", m.relative_rms},
                                {"rmse", m.rmse},
                                {"psnr_db", m.psnr_db},
                                {"psnr_peak", m.peak},
                                {"max_error", m.max_error},
                                {"payload_bytes", m.payload_bytes},
                                {"file_bytes", m.file_bytes},
                                {"raw_half_bytes", m.raw_half_bytes},
                                {"zip_half_bytes", m.zip_half_bytes},
                                {"ratio_raw_half", m.ratio_raw_half()},
                                {"ratio_zip_half", m.ratio_zip_half()},
                                {"heat_maps", maps.size()}};
            print(j.dump(2) + "\n");
            return 0;
        }
        std::string out;
        out += fmt::format("compressed:      {} ({} {} x {}, {} weights)\n", o->input, to_string(c.method), c.clusters,
                           c.components, to_string(c.encoding));
        out += fmt::format("relative RMS:    {:.6f}\n", m.relative_rms);
        out += fmt::format("PSNR:            {:.2f} dB (peak = 99.9th percentile = {:.4g})\n", m.psnr_db, m.peak);
        out += fmt::format("max error:       {:.4g} (RMSE {:.4g})\n", m.max_error, m.rmse);
        out += fmt::format("bytes:           {} file, {} payload\n", m.file_bytes, m.payload_bytes);
        out += fmt::format("vs raw HALF:     {} bytes, 1:{:.1f}\n", m.raw_half_bytes, m.ratio_raw_half());
        out += fmt::format("vs ZIP HALF EXR: {} bytes, 1:{:.1f}\n", m.zip_half_bytes, m.ratio_zip_half());
        if (!maps.empty()) out += fmt::format("heat maps:       {} PNGs in {}\n", maps.size(), o->heatmap);
        print(out);
        return 0;
    };
}

}  // namespace slf::app
