#include "command.h"

#include "slf/core/parallel.h"
#include "slf/directions/resample.h"
#include "slf/slf/exr_io.h"

namespace slf::app {

std::function<int()> setup_resample(CLI::App& sub) {
    struct Options {
        std::string input, output, directions, compression = "zip";
        bool as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("FILE", o->input, "Raw SLF (.exr)")->required();
    sub.add_option("-o,--output", o->output, "Output raw SLF (.exr)")->required();
    sub.add_option("--directions", o->directions, "Target direction set (default: keep)");
    sub.add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    sub.add_option("--compression", o->compression, "EXR compression: none, zip, piz");
    return [o] {
        SlfWriteOptions wo;
        wo.compression = parse_compression(o->compression, "--compression");
        wo.pixel_type = o->as_float ? ExrPixelType::Float : ExrPixelType::Half;
        SurfaceLightField slf = progress_stage("read", o->input, [&] { return read_slf_exr(o->input); });
        if (!o->directions.empty()) {
            // As SurfaceLightField::resampled, texel by texel with progress.
            const DirectionSet to = DirectionSet::parse(o->directions, "--directions");
            SurfaceLightField out(slf.width(), slf.height(), to);
            out.set_provenance(slf.provenance());
            const Resampler resampler(slf.directions(), to);
            Progress progress("resample", slf.texel_count(), "texels");
            parallel_for(slf.texel_count(), 4096, [&](std::size_t b, std::size_t e) {
                for (std::size_t t = b; t < e; ++t) {
                    out.set_valid(t, slf.valid(t));
                    resampler.apply(slf.texel(t), out.texel(t), SurfaceLightField::kChannels);
                }
                progress.add(e - b);
            });
            progress.finish(fmt::format("{} -> {}", slf.directions().name(), to.name()));
            slf = std::move(out);
        }
        progress_stage("write", o->output, [&] { write_slf_exr(o->output, slf, wo); });
        return 0;
    };
}

}  // namespace slf::app
