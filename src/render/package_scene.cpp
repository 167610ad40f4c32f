#include "slf/render/package_scene.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/render/reference_renderer.h"
#include "slf/slf/exr_io.h"

#include <cmath>

namespace slf {

namespace {

// A textured object's diffuse share (docs/file-formats.md): the SLF atlas's W x H, RGB in [0, 1].
std::vector<Vec3f> read_diffuse_share(const std::filesystem::path& path, const CompressedSlf& c) {
    const RgbaImage img = read_rgba_exr(path);
    if (img.width != c.atlas_width || img.height != c.atlas_height)
        throw Error(path.string(), fmt::format("a diffuse share of the SLF atlas's {} x {} texels", c.atlas_width, c.atlas_height),
                    fmt::format("{} x {}", img.width, img.height));
    std::vector<Vec3f> share(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height));
    for (std::size_t t = 0; t < share.size(); ++t)
        for (int ch = 0; ch < 3; ++ch) {
            const float v = img.rgba[4 * t + static_cast<std::size_t>(ch)];
            if (!(v >= 0 && v <= 1))
                throw Error(path.string(), "diffuse shares in [0, 1]",
                            fmt::format("{} at texel ({}, {})", v, t % static_cast<std::size_t>(img.width),
                                        t / static_cast<std::size_t>(img.width)));
            share[t][ch] = v;
        }
    return share;
}

}  // namespace

PackageScene load_package_scene(const std::filesystem::path& folder) {
    PackageScene s;
    s.manifest = read_package(folder);
    const PackageManifest& m = s.manifest;
    s.slfcs.reserve(m.objects.size());
    for (std::size_t i = 0; i < m.objects.size(); ++i) {
        const PackageObject& o = m.objects[i];
        s.slfcs.push_back(read_slfc(o.slfc));
        s.meshes.push_back(prepare_mesh_for_rendering(load_mesh(o.mesh), o.mesh.string()));
        check_atlas_fits(s.meshes.back(), s.slfcs.back(), o.slfc.string());
        s.albedo.emplace_back();
        if (!o.albedo_detail.empty()) {
            const AlbedoAtlas a = read_albedo_png(o.albedo_detail);
            const CompressedSlf& c = s.slfcs.back();
            int side = c.atlas_width;
            while (side < a.side) side *= 2;
            if (c.atlas_width != c.atlas_height || side != a.side || (o.albedo_side > 0 && o.albedo_side != a.side))
                throw Error(
                    o.albedo_detail.string(),
                    fmt::format("a square albedo detail atlas of the SLF atlas's side ({} x {}) times a power of two{}", c.atlas_width,
                                c.atlas_height, o.albedo_side > 0 ? fmt::format(", {} as the manifest says", o.albedo_side) : ""),
                    fmt::format("{} x {}", a.side, a.side));
            s.albedo.back() = albedo_mip_chain(a);
        }
        s.diffuse.emplace_back();
        if (!o.albedo_detail.empty() && !o.diffuse_share.empty())
            s.diffuse.back() = diffuse_at_levels(s.slfcs.back(), read_diffuse_share(o.diffuse_share, s.slfcs.back()));
        s.parts.push_back({PackageScene::Kind::Object, i});
    }
    for (std::size_t i = 0; i < m.surfaces.size(); ++i) {
        s.meshes.push_back(load_mesh(m.surfaces[i].mesh));
        s.parts.push_back({PackageScene::Kind::Surface, i});
    }
    for (std::size_t i = 0; i < m.lights.size(); ++i) {
        const QuadLight& l = m.lights[i];
        s.meshes.push_back(make_quad_mesh(l.corner, l.edge_u, l.edge_v));
        s.parts.push_back({PackageScene::Kind::Light, i});
    }
    if (!m.environment_map.empty()) s.environment_map = read_rgba_exr(m.environment_map);
    return s;
}

PackageDraws upload_package_scene(PackageScene& s, const SlfDrawSettings& settings) {
    PackageDraws d;
    const PackageManifest& m = s.manifest;
    SLF_CHECK(s.slfcs.size() == m.objects.size(), "{} .slfc files for {} objects (uploaded twice?)", s.slfcs.size(), m.objects.size());
    for (std::size_t i = 0; i < s.meshes.size(); ++i) {
        const PackageScene::Part& p = s.parts[i];
        d.gpu.push_back(std::make_unique<GpuMesh>(s.meshes[i]));
        const Material* material = nullptr;
        if (p.kind == PackageScene::Kind::Object) {
            d.materials.push_back(std::make_unique<SlfMaterial>(s.slfcs[p.index], s.meshes[i], m.objects[p.index].slfc.string()));
            d.materials.back()->settings() = settings;
            d.materials.back()->set_emission(m.objects[p.index].material.emission);
            if (const auto& pm = m.objects[p.index].planar_mirror) {
                PlanarMirror mirror;
                mirror.plane = pm->plane;
                mirror.fraction = m.objects[p.index].material.mirror;
                mirror.mean_reflected = pm->mean_reflected;
                d.materials.back()->set_planar_mirror(mirror);
            }
            if (const auto& pp = m.objects[p.index].mirror_probe) {
                MirrorProbe probe;
                probe.centre = pp->centre;
                probe.fraction = m.objects[p.index].material.mirror;
                probe.mean_reflected = pp->mean_reflected;
                d.materials.back()->set_mirror_probe(probe);
            }
            if (!s.albedo[p.index].empty()) {
                const AlbedoLevels& diffuse = s.diffuse[p.index];
                d.materials.back()->set_albedo_detail(s.albedo[p.index], m.objects[p.index].albedo_detail.string(),
                                                      diffuse.empty() ? nullptr : &diffuse);
                d.albedo_bytes += d.materials.back()->albedo_bytes();
            }
            d.texture_bytes += d.materials.back()->texture_bytes();
            material = d.materials.back().get();
        } else {
            d.flat.push_back(std::make_unique<EmissiveMaterial>(p.kind == PackageScene::Kind::Surface ? m.surfaces[p.index].emission
                                                                                                      : m.lights[p.index].radiance));
            material = d.flat.back().get();
        }
        d.draws.push_back({d.gpu.back().get(), material});
    }
    if (s.environment_map)
        d.background = std::make_unique<EnvironmentBackground>(*s.environment_map, m.environment_scale, m.environment_rotate_deg,
                                                               m.environment_map.string());
    s.slfcs.clear();
    s.slfcs.shrink_to_fit();
    s.albedo.clear();
    s.albedo.shrink_to_fit();
    s.diffuse.clear();
    s.diffuse.shrink_to_fit();
    s.environment_map.reset();
    return d;
}

}  // namespace slf
