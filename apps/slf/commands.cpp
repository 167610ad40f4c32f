// The table of `slf` subcommands: {name, summary, setup}. Add a line here and a cmd_<name>.cpp.
#include "command.h"

namespace slf::app {

std::span<const Command> commands() {
    static const Command kCommands[] = {
        {"info", "Describe what an SLF file holds (size, directions, value range, bytes)", setup_info},
        {"import", "Build an SLF from a folder of per-view EXR images and directions.json", setup_import},
        {"export", "Write an SLF as a folder of per-view EXR images and directions.json", setup_export},
        {"export-gltf", "Write the baked result as glTF 2.0 (.glb/.gltf): lightmaps as emissive textures, L1 directional coefficients",
         setup_export_gltf},
        {"slices", "Write a contact sheet of view slices (PNG), labelled with their directions", setup_slices},
        {"synth", "Synthesise an analytic SLF (and its mesh) with exactly known radiance", setup_synth},
        {"resample", "Resample an SLF to another direction set and/or pixel type", setup_resample},
        {"bake", "Path-trace a scene: incoming SLF, reference outgoing SLF, camera images", setup_bake},
        {"scene", "Scene contents, its object as an OBJ, scene import, a generated large interior", setup_scene},
        {"compress", "Compress an SLF by local PCA (or PCA, VQ) into a .slfc file", setup_compress},
        {"decompress", "Reconstruct a raw SLF (.exr) from a .slfc file", setup_decompress},
        {"eval", "Error metrics and heat maps of a .slfc file against its reference SLF", setup_eval},
        {"btf", "BTF materials: info, slices, make (synthetic), import (UBO2003 folders)", setup_btf},
        {"generate", "Outgoing SLF from an incoming SLF and a BTF (naive, sh:N, wavelet:K)", setup_generate},
        {"swap", "Material swap: generate + compress into .slfc, timed per stage (or one object of a .slfscene)", setup_swap},
        {"precompute", "Whole scene: bake, generate and compress every object into a scene package (.slfscene)", setup_precompute},
        {"fidelity",
         "Trust report: real-time render vs converged path-traced reference (one object with its error budget per stage, "
         "or a package's whole frame per object)",
         setup_fidelity},
        {"rd", "Rate-distortion study: local PCA, PCA and VQ over sizes (Markdown, JSON, PNG)", setup_rd},
        {"render", "Render a .slfc on its mesh headless (EGL) to PNG and HDR EXR; --views N turntable", setup_render},
        {"view", "Interactive viewer (GLFW + Dear ImGui): a .slfc (orbit) or a whole .slfscene (fly-through, picking)", setup_view},
    };
    return kCommands;
}

}  // namespace slf::app
