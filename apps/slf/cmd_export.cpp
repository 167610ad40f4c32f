#include "command.h"

#include "slf/slf/view_folder.h"

namespace slf::app {

std::function<int()> setup_export(CLI::App& sub) {
    struct Options {
        std::string input, dir;
        bool as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("FILE", o->input, "Raw SLF (.exr)")->required();
    sub.add_option("-o,--output", o->dir, "Output folder")->required();
    sub.add_flag("--float", o->as_float, "Write FLOAT images instead of HALF");
    return [o] {
        SurfaceLightField slf = read_slf_exr(o->input);
        export_view_folder(slf, o->dir, o->as_float ? ExrPixelType::Float : ExrPixelType::Half);
        return 0;
    };
}

}  // namespace slf::app
