#include "command.h"

#include "slf/core/image.h"
#include "slf/slf/contact_sheet.h"
#include "slf/slf/exr_io.h"

namespace slf::app {

std::function<int()> setup_slices(CLI::App& sub) {
    struct Options {
        std::string input, output;
        std::size_t count = 0;
        std::vector<std::size_t> pick;
        int tile = 192;
        float exposure = 0;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("FILE", o->input, "Raw SLF (.exr)")->required();
    sub.add_option("-o,--output", o->output, "Contact sheet (.png, .jpg; the format follows the extension)")->required();
    sub.add_option("--count", o->count, "Number of slices, spread over the directions (default: all, at most 64)");
    sub.add_option("--pick", o->pick, "Explicit direction indices")->delimiter(',');
    sub.add_option("--tile", o->tile, "Longest side of a slice in pixels")->check(CLI::Range(8, 4096));
    auto* ev = sub.add_option("--exposure", o->exposure, "Exposure in EV (default: automatic)");
    return [o, ev] {
        check_ldr_image_output(o->output, "--output");
        SurfaceLightField slf = read_slf_exr(o->input);
        ContactSheetOptions co;
        co.count = o->count;
        co.directions = o->pick;
        co.tile = o->tile;
        if (ev->count() > 0) co.exposure_ev = o->exposure;
        write_image(o->output, make_contact_sheet(slf, co));
        return 0;
    };
}

}  // namespace slf::app
