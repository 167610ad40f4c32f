#include "command.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/slf/exr_io.h"

namespace slf::app {

std::function<int()> setup_decompress(CLI::App& sub) {
    struct Options {
        std::string input, output, compression = "zip";
        int level = 0;
        bool as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("INPUT", o->input, "Compressed SLF (.slfc)")->required();
    sub.add_option("-o,--output", o->output, "Raw SLF (.exr)")->required();
    sub.add_option("--level", o->level, "Spatial mip level to reconstruct")->check(CLI::Range(0, 64));
    sub.add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    sub.add_option("--compression", o->compression, "EXR compression: none, zip, piz");
    return [o] {
        SlfWriteOptions wo;
        wo.compression = parse_compression(o->compression, "--compression");
        wo.pixel_type = o->as_float ? ExrPixelType::Float : ExrPixelType::Half;
        CompressedSlf c = read_slfc(o->input);
        if (static_cast<std::size_t>(o->level) >= c.levels.size())
            throw Error("--level", fmt::format("a level below {} (the file's level count)", c.levels.size()),
                        std::to_string(o->level));
        write_slf_exr(o->output, c.decompress(o->level), wo);
        return 0;
    };
}

}  // namespace slf::app
