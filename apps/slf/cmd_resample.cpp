#include "command.h"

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
        SurfaceLightField slf = read_slf_exr(o->input);
        if (!o->directions.empty()) slf = slf.resampled(DirectionSet::parse(o->directions, "--directions"));
        write_slf_exr(o->output, slf, wo);
        return 0;
    };
}

}  // namespace slf::app
