#include "command.h"

#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"

namespace slf::app {

std::function<int()> setup_synth(CLI::App& sub) {
    struct Options {
        std::string output, mesh_out, directions = "parabolic:8", compression = "zip";
        int size = 256, mesh_resolution = 24;
        bool as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("-o,--output", o->output, "Output raw SLF (.exr)")->required();
    sub.add_option("--size", o->size, "Atlas width and height in texels")->check(CLI::Range(4, 8192));
    sub.add_option("--directions", o->directions, "Direction set: parabolic:N, uniform:N, hemicube, ubo81");
    sub.add_option("--mesh-out", o->mesh_out, "Also write the mesh the atlas covers (OBJ with UVs)");
    sub.add_option("--mesh-resolution", o->mesh_resolution, "Quads per cube face side")->check(CLI::Range(1, 512));
    sub.add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    sub.add_option("--compression", o->compression, "EXR compression: none, zip, piz");
    return [o] {
        DirectionSet set = DirectionSet::parse(o->directions, "--directions");
        SlfWriteOptions wo;
        wo.compression = parse_compression(o->compression, "--compression");
        wo.pixel_type = o->as_float ? ExrPixelType::Float : ExrPixelType::Half;
        SynthObject object;
        SurfaceLightField slf = object.make_slf(o->size, o->size, set);
        const TriangleMesh mesh = object.make_mesh(o->mesh_resolution);
        slf.provenance().kind = SlfKind::Synthetic;
        slf.provenance().scene = "synth";
        slf.provenance().mesh_hash = mesh_hash(mesh.positions, mesh.uvs, mesh.triangles);
        slf.provenance().tool = "slf synth";
        check_outputs({{"-o", o->output}, {"--mesh-out", o->mesh_out}}, {});
        progress_stage("write", o->output, [&] { write_slf_exr(o->output, slf, wo); });
        if (!o->mesh_out.empty()) write_obj(o->mesh_out, mesh);
        return 0;
    };
}

}  // namespace slf::app
