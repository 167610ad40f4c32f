// slf btf info|slices|make|import: BTF files (docs/file-formats.md, "BTF files").
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/material/btf_io.h"
#include "slf/material/synthetic.h"
#include "slf/material/ubo_import.h"
#include "slf/slf/contact_sheet.h"

#include <nlohmann/json.hpp>

namespace slf::app {

namespace {

// The slices of one light direction as an SLF over the view directions (tile = atlas), so the
// SLF contact sheet draws them.
SurfaceLightField light_slice(const Btf& btf, std::size_t light) {
    SurfaceLightField slf(btf.width(), btf.height(), btf.views());
    for (std::size_t s = 0; s < btf.texel_count(); ++s)
        for (std::size_t v = 0; v < btf.view_count(); ++v) slf.set_radiance(s, v, btf.value(s, light, v));
    return slf;
}

std::size_t nearest_light(const Btf& btf, float theta_deg, float phi_deg) {
    const Vec3f w(std::sin(radians(theta_deg)) * std::cos(radians(phi_deg)), std::sin(radians(theta_deg)) * std::sin(radians(phi_deg)),
                  std::cos(radians(theta_deg)));
    std::size_t best = 0;
    for (std::size_t l = 0; l < btf.light_count(); ++l)
        if (btf.lights().direction(l).dot(w) > btf.lights().direction(best).dot(w)) best = l;
    return best;
}

}  // namespace

std::function<int()> setup_btf(CLI::App& sub) {
    struct Options {
        std::string input, output, preset, folder, directions = "ubo81", views, compression = "zip";
        int size = 64, tile = 128, max_side = 0;
        std::uint64_t seed = 1;
        float light_theta = 0, light_phi = 0, scale = 1, exposure = 0;
        std::size_t count = 16;
        bool json = false, as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.require_subcommand(1);
    CLI::App* info = sub.add_subcommand("info", "Describe a BTF file (tile, directions, value range, albedo)");
    info->add_option("FILE", o->input, "BTF (.btf.exr)")->required();
    info->add_flag("--json", o->json, "Machine-readable summary");
    CLI::App* slices = sub.add_subcommand("slices", "Contact sheet of the view slices under one light (PNG)");
    slices->add_option("FILE", o->input, "BTF (.btf.exr)")->required();
    slices->add_option("-o,--output", o->output, "Contact sheet (.png, .jpg; the format follows the extension)")->required();
    slices->add_option("--light-theta", o->light_theta, "Light angle from the normal, degrees (nearest light)")
        ->check(CLI::Range(0.0f, 90.0f));
    slices->add_option("--light-phi", o->light_phi, "Light azimuth, degrees");
    slices->add_option("--count", o->count, "Number of view slices");
    slices->add_option("--tile", o->tile, "Longest side of a slice in pixels")->check(CLI::Range(8, 4096));
    auto* ev = slices->add_option("--exposure", o->exposure, "Exposure in EV (default: automatic)");
    CLI::App* make = sub.add_subcommand("make", "Render a synthetic BTF from micro-geometry (or an analytic one)");
    make->add_option("PRESET", o->preset, "leather-light, fabric, brushed-metal, lambert:A|R,G,B, ggx:ALPHA[:A|R,G,B]")->required();
    make->add_option("-o,--output", o->output, "BTF (.btf.exr)")->required();
    make->add_option("--size", o->size, "Spatial texels per tile side")->check(CLI::Range(1, 1024));
    make->add_option("--directions", o->directions, "Light (and view) direction set: ubo81, hemicube, uniform:N, parabolic:N");
    make->add_option("--view-directions", o->views, "View direction set (default: as --directions)");
    make->add_option("--seed", o->seed, "Seed of the micro-geometry");
    make->add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    CLI::App* import = sub.add_subcommand("import", "Import a folder of per-(light, view) images named by angles (UBO2003)");
    import->add_option("FOLDER", o->folder, "Folder of tl<T>_pl<P>_tv<T>_pv<P>.(exr|png|jpg) images")->required();
    import->add_option("-o,--output", o->output, "BTF (.btf.exr)")->required();
    import->add_option("--scale", o->scale, "Multiplies every value (to apparent BRDF units)");
    import->add_option("--max-side", o->max_side, "Box-downsample images larger than this");
    import->add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    return [o, info, slices, make, import, ev] {
        BtfWriteOptions wo;
        wo.pixel_type = o->as_float ? ExrPixelType::Float : ExrPixelType::Half;
        if (info->parsed()) {
            BtfFileInfo fi = read_btf_info(o->input);
            Btf btf = read_btf_exr(o->input);
            BtfStats st = compute_btf_stats(btf);
            if (o->json) {
                nlohmann::json j = {{"file", o->input},
                                    {"version", fi.version},
                                    {"name", fi.name},
                                    {"tile", {fi.width, fi.height}},
                                    {"lights", fi.lights.name()},
                                    {"light_count", fi.lights.size()},
                                    {"views", fi.views.name()},
                                    {"view_count", fi.views.size()},
                                    {"pixel_type", to_string(fi.pixel_type)},
                                    {"compression", fi.compression},
                                    {"file_bytes", fi.file_bytes},
                                    {"min", {st.min.x(), st.min.y(), st.min.z()}},
                                    {"max", {st.max.x(), st.max.y(), st.max.z()}},
                                    {"mean_albedo", {st.mean_albedo.x(), st.mean_albedo.y(), st.mean_albedo.z()}}};
                print(j.dump(2) + "\n");
            } else {
                print(fmt::format(
                    "{}\n  name        {}\n  tile        {} x {} texels\n  lights      {} ({} directions)\n"
                    "  views       {} ({} directions)\n  pixels      {}, {} compression, {:.1f} MB on disk\n"
                    "  values      min {:.4g} {:.4g} {:.4g}, max {:.4g} {:.4g} {:.4g}\n"
                    "  albedo      {:.3f} {:.3f} {:.3f} (mean directional-hemispherical reflectance)\n",
                    o->input, fi.name.empty() ? "-" : fi.name, fi.width, fi.height, fi.lights.name(), fi.lights.size(), fi.views.name(),
                    fi.views.size(), to_string(fi.pixel_type), fi.compression, fi.file_bytes / 1e6, st.min.x(), st.min.y(), st.min.z(),
                    st.max.x(), st.max.y(), st.max.z(), st.mean_albedo.x(), st.mean_albedo.y(), st.mean_albedo.z()));
            }
            return 0;
        }
        if (slices->parsed()) {
            check_ldr_image_output(o->output, "--output");
            Btf btf = read_btf_exr(o->input);
            ContactSheetOptions co;
            co.count = o->count;
            co.tile = o->tile;
            if (ev->count() > 0) co.exposure_ev = o->exposure;
            write_image(o->output, make_contact_sheet(light_slice(btf, nearest_light(btf, o->light_theta, o->light_phi)), co));
            return 0;
        }
        if (make->parsed()) {
            SyntheticBtfOptions so;
            so.size = o->size;
            so.lights = DirectionSet::parse(o->directions, "--directions");
            so.views = o->views.empty() ? so.lights : DirectionSet::parse(o->views, "--view-directions");
            so.seed = o->seed;
            Btf btf = progress_stage("btf make", o->preset, [&] { return make_synthetic_btf(o->preset, so, "PRESET"); });
            progress_stage("write", o->output, [&] { write_btf_exr(o->output, btf, wo); });
            return 0;
        }
        UboImportOptions io;
        io.scale = o->scale;
        io.max_side = o->max_side;
        Btf imported = import_ubo_folder(o->folder, io);
        progress_stage("write", o->output, [&] { write_btf_exr(o->output, imported, wo); });
        return 0;
    };
}

}  // namespace slf::app
