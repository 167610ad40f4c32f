#include "command.h"

#include "slf/package/lightmap.h"
#include "slf/slf/view_folder.h"

namespace slf::app {

std::function<int()> setup_export(CLI::App& sub) {
    struct Options {
        std::string input, dir;
        bool as_float = false, dilate = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("FILE", o->input, "Raw SLF (.exr)")->required();
    sub.add_option("-o,--output", o->dir,
                   "Output folder: view_NNN.exr (RGBA, A = validity) and directions.json. Image rows are atlas rows: "
                   "row 0 (the top of the image) holds v near 0, v grows downwards -- glTF's texture convention, no flip")
        ->required();
    sub.add_flag("--float", o->as_float, "Write FLOAT images instead of HALF");
    sub.add_flag("--dilate", o->dilate,
                 "Fill the texels outside the charts (alpha 0) from the charts: 4 rings of neighbour averages, then "
                 "push-pull for the rest, so that textures filtered at chart borders never blend in black");
    return [o] {
        SurfaceLightField slf = read_slf_exr(o->input);
        if (o->dilate)
            progress_stage("dilate", "every invalid texel filled",
                           [&] { fill_invalid_texels(slf.data(), slf.texel_stride(), slf.width(), slf.height(), slf.mask()); });
        export_view_folder(slf, o->dir, o->as_float ? ExrPixelType::Float : ExrPixelType::Half);
        return 0;
    };
}

}  // namespace slf::app
