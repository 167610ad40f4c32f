#include "command.h"

#include "slf/slf/view_folder.h"

namespace slf::app {

std::function<int()> setup_import(CLI::App& sub) {
    struct Options {
        std::string dir, output, manifest, resample;
        bool as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("DIR", o->dir, "Folder of per-view EXR images with directions.json")->required();
    sub.add_option("-o,--output", o->output, "Output raw SLF (.exr)")->required();
    sub.add_option("--directions", o->manifest, "Manifest to use instead of DIR/directions.json");
    sub.add_option("--resample", o->resample, "Resample to this direction set, e.g. parabolic:8");
    sub.add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    return [o] {
        SurfaceLightField slf = import_view_folder(o->dir, o->manifest);
        slf.provenance().kind = SlfKind::Imported;
        slf.provenance().source_directions = slf.directions().name();
        slf.provenance().tool = "slf import";
        if (!o->resample.empty()) slf = slf.resampled(DirectionSet::parse(o->resample, "--resample"));
        SlfWriteOptions wo;
        wo.pixel_type = o->as_float ? ExrPixelType::Float : ExrPixelType::Half;
        progress_stage("write", o->output, [&] { write_slf_exr(o->output, slf, wo); });
        return 0;
    };
}

}  // namespace slf::app
