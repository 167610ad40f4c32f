#include "command.h"

#include "slf/core/parallel.h"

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
        CompressedSlf c = progress_stage("read", o->input, [&] { return read_slfc(o->input); });
        if (static_cast<std::size_t>(o->level) >= c.levels.size())
            throw Error("--level", fmt::format("a level below {} (the file's level count)", c.levels.size()), std::to_string(o->level));
        // As CompressedSlf::decompress, texel by texel with progress.
        const CompressedLevel& lv = c.levels[o->level];
        SurfaceLightField slf(lv.width, lv.height, c.directions());
        slf.set_provenance(c.provenance);  // the field it reconstructs is what was compressed
        Progress progress("decompress", lv.texel_count(), "texels");
        parallel_for(lv.texel_count(), 4096, [&](std::size_t b, std::size_t e) {
            for (std::size_t t = b; t < e; ++t) {
                slf.set_valid(t, lv.valid[t] != 0);
                if (lv.valid[t]) c.reconstruct(lv, t, slf.texel(t));
                else std::fill(slf.texel(t), slf.texel(t) + slf.texel_stride(), 0.0f);
            }
            progress.add(e - b);
        });
        progress.finish(fmt::format("level {}: {} x {} texels", o->level, lv.width, lv.height));
        progress_stage("write", o->output, [&] { write_slf_exr(o->output, slf, wo); });
        return 0;
    };
}

}  // namespace slf::app
