#include "slf/package/gltf_export.h"

#include "gltf_writer.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/core/image.h"
#include "slf/core/progress.h"
#include "slf/directions/frame.h"
#include "slf/package/lightmap.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>

namespace slf {

namespace fs = std::filesystem;

namespace {

struct GltfVertices {
    std::vector<Vec3f> positions, normals;
    std::vector<std::array<float, 4>> tangents;
    std::vector<Vec2f> uvs;
};

// glTF axes; unit normals; tangents as the texel frame's t (Frame::from_normal_tangent, the
// bake's), w = +1 so that cross(NORMAL, TANGENT.xyz) is the frame's b.
GltfVertices to_gltf_vertices(const Mesh& m, bool with_tangents) {
    Mesh mesh = m;
    if (!mesh.has_normals()) compute_vertex_normals(mesh);
    if (with_tangents && mesh.tangents.size() != mesh.positions.size()) compute_vertex_tangents(mesh);
    GltfVertices v;
    const std::size_t n = mesh.positions.size();
    v.positions.resize(n);
    v.normals.resize(n);
    v.uvs = mesh.has_uvs() ? mesh.uvs : std::vector<Vec2f>(n, Vec2f::Zero());
    if (with_tangents) v.tangents.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        v.positions[i] = gltf::to_gltf_axes(mesh.positions[i]);
        Vec3f normal = mesh.normals[i];
        if (!(normal.squaredNorm() > 1e-20f) || !normal.allFinite()) normal = Vec3f::UnitZ();
        const Frame f = with_tangents ? Frame::from_normal_tangent(normal.normalized(), mesh.tangents[i])
                                      : Frame::from_normal(normal.normalized());
        v.normals[i] = gltf::to_gltf_axes(f.n);
        if (with_tangents) {
            const Vec3f t = gltf::to_gltf_axes(f.t);
            v.tangents[i] = {t.x(), t.y(), t.z(), 1.0f};
        }
    }
    return v;
}

std::vector<std::uint8_t> emissive_png(const BakedLightmap& lm, float scale) {
    Image8 img(lm.width, lm.height);
    for (int y = 0; y < lm.height; ++y)
        for (int x = 0; x < lm.width; ++x) {
            const float* p = &lm.mean[(static_cast<std::size_t>(y) * lm.width + x) * 3];
            img.at(x, y) = {encode_srgb8(p[0] / scale), encode_srgb8(p[1] / scale), encode_srgb8(p[2] / scale)};
        }
    return encode_png(img);
}

// Coefficient i of every texel as linear 8-bit codes: c = offset + scale * q / 255 per channel.
std::vector<std::uint8_t> coefficient_png(const BakedLightmap& lm, int i, std::array<float, 3>& offset, std::array<float, 3>& scale) {
    const std::size_t n = static_cast<std::size_t>(lm.width) * lm.height;
    for (int ch = 0; ch < 3; ++ch) {
        float lo = 0, hi = 0;
        bool any = false;
        for (std::size_t t = 0; t < n; ++t) {
            const float c = lm.sh[(t * kLightmapShCoefficients + i) * 3 + ch];
            if (!any) lo = hi = c, any = true;
            lo = std::min(lo, c), hi = std::max(hi, c);
        }
        offset[ch] = lo;
        scale[ch] = hi - lo;
    }
    Image8 img(lm.width, lm.height);
    for (std::size_t t = 0; t < n; ++t) {
        std::uint8_t q[3];
        for (int ch = 0; ch < 3; ++ch) {
            const float c = lm.sh[(t * kLightmapShCoefficients + i) * 3 + ch];
            const float u = scale[ch] > 0 ? (c - offset[ch]) / scale[ch] : 0.0f;
            q[ch] = static_cast<std::uint8_t>(std::lround(std::clamp(u, 0.0f, 1.0f) * 255.0f));
        }
        img.at(static_cast<int>(t % lm.width), static_cast<int>(t / lm.width)) = {q[0], q[1], q[2]};
    }
    return encode_png(img);
}

std::string image_name(const std::string& object, const std::string& what) { return portable_file_name(object + "_" + what); }

// emissiveFactor x emissiveStrength = scale: factor min(scale, 1), strength max(scale, 1).
void set_emission(nlohmann::json& material, gltf::Writer& w, const Vec3f& factor_rgb, float scale) {
    const float f = std::min(scale, 1.0f);
    material["emissiveFactor"] = {factor_rgb.x() * f, factor_rgb.y() * f, factor_rgb.z() * f};
    if (scale > 1) {
        material["extensions"]["KHR_materials_emissive_strength"] = {{"emissiveStrength", scale}};
        w.use_extension("KHR_materials_emissive_strength");
    }
}

nlohmann::json black_material(const std::string& name, gltf::Writer& w) {
    w.use_extension("KHR_materials_specular");
    return {{"name", name},
            {"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}, {"metallicFactor", 0}, {"roughnessFactor", 1}}},
            {"extensions", {{"KHR_materials_specular", {{"specularFactor", 0}}}}}};
}

int add_material(gltf::Writer& w, nlohmann::json material) {
    auto& list = w.json()["materials"];
    list.push_back(std::move(material));
    return static_cast<int>(list.size()) - 1;
}

constexpr float kCameraZNear = 0.01f;  // metres: glTF requires a near plane; no zfar (infinite)

}  // namespace

GltfCameraPose gltf_camera_pose(const SceneCamera& c) {
    GltfCameraPose pose;
    pose.translation = gltf::to_gltf_axes(c.position);
    Vec3f forward = gltf::to_gltf_axes(c.look_at - c.position);
    forward = forward.squaredNorm() > 0 && forward.allFinite() ? Vec3f(forward.normalized()) : Vec3f(0, 0, -1);
    const Vec3f back = -forward;  // the camera's +z
    Vec3f up = gltf::to_gltf_axes(c.up);
    Vec3f right = up.cross(back);
    if (!(right.norm() > 1e-6f)) {  // up along the view: the scene's +z (glTF +y), else the scene's +y (glTF -z)
        up = std::abs(forward.y()) < 0.999f ? Vec3f(0, 1, 0) : Vec3f(0, 0, -1);
        right = up.cross(back);
    }
    right.normalize();
    Eigen::Matrix3f r;
    r.col(0) = right;
    r.col(1) = back.cross(right);
    r.col(2) = back;
    const Eigen::Quaternionf q = Eigen::Quaternionf(r).normalized();
    pose.rotation = {q.x(), q.y(), q.z(), q.w()};
    return pose;
}

GltfExportReport export_gltf(const std::vector<GltfObjectInput>& objects, const std::vector<GltfEmitterInput>& emitters,
                             const fs::path& output, const GltfExportOptions& options) {
    if (!gltf::is_gltf_path(output))
        throw Error(output.string(), "a glTF output (.glb, or .gltf with side files)",
                    fmt::format("the extension '{}'", output.extension().string()));
    for (const auto& ob : objects) {
        if (!ob.mesh.has_uvs()) throw Error(ob.name, "a mesh with its atlas uvs", "a mesh without texture coordinates");
        if (ob.slfc.levels.empty()) throw Error(ob.name, "a compressed SLF with a level 0", "no levels");
    }
    gltf::Writer w(output);
    GltfExportReport report;
    Progress progress("export-gltf", objects.size(), "objects");
    for (const auto& ob : objects) {
        const BakedLightmap lm = bake_lightmap(ob.slfc, 0, options.fill_gutters, ob.added_radiance);
        GltfExportObjectReport r;
        r.name = ob.name;
        r.width = lm.width;
        r.height = lm.height;
        r.triangles = ob.mesh.triangles.size();
        r.lightmap_max = lm.mean_max();
        r.lightmap_mean = lm.mean_average();
        const float scale = r.lightmap_max > 0 ? r.lightmap_max : 1.0f;

        nlohmann::json material = black_material(ob.name, w);
        const int emissive = w.add_texture(w.add_png(emissive_png(lm, scale), image_name(ob.name, "lightmap")));
        material["emissiveTexture"] = {{"index", emissive}, {"texCoord", 1}};
        set_emission(material, w, Vec3f::Ones(), r.lightmap_max);
        if (options.directional) {
            nlohmann::json coefficients = nlohmann::json::array();
            for (int i = 0; i < kLightmapShCoefficients; ++i) {
                std::array<float, 3> offset{}, step{};
                const std::vector<std::uint8_t> png = coefficient_png(lm, i, offset, step);
                const int tex = w.add_texture(w.add_png(png, image_name(ob.name, fmt::format("sh{}", i))));
                coefficients.push_back({{"index", tex}, {"texCoord", 1}, {"offset", offset}, {"scale", step}});
            }
            material["extensions"][kDirectionalLightmapExtension] = {{"basis", "sh-l1"},
                                                                     {"frame", "tangent"},
                                                                     {"encoding", "linear-unorm8"},
                                                                     {"coefficients", coefficients},
                                                                     {"viewDirections", ob.slfc.directions().name()},
                                                                     {"atlasSize", {lm.width, lm.height}}};
            w.use_extension(kDirectionalLightmapExtension);
        }
        if (!ob.albedo_detail.empty()) {
            // The base texture beside the baked light: the albedo detail atlas in atlas space.
            std::ifstream in(ob.albedo_detail, std::ios::binary);
            const std::vector<std::uint8_t> png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            if (!in.good() && !in.eof()) throw Error(ob.albedo_detail.string(), "a readable albedo detail atlas", "a read error");
            const int tex = w.add_texture(w.add_png(png, image_name(ob.name, "albedo")));
            material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", tex}, {"texCoord", 1}};
            material["extensions"][kAlbedoDetailExtension] = {{"texture", {{"index", tex}, {"texCoord", 1}}},
                                                              {"colourSpace", "srgb"},
                                                              {"side", ob.albedo_side},
                                                              {"atlasSize", {lm.width, lm.height}}};
            w.use_extension(kAlbedoDetailExtension);
            r.albedo_side = ob.albedo_side;
        }
        const int mat = add_material(w, std::move(material));
        const GltfVertices v = to_gltf_vertices(ob.mesh, true);
        w.add_triangle_mesh(ob.name, v.positions, v.normals, v.tangents, v.uvs, ob.mesh.triangles, mat);
        report.objects.push_back(r);
        progress.add(1);
    }
    for (const auto& em : emitters) {
        if (em.mesh.triangles.empty()) continue;
        nlohmann::json material = black_material(em.name, w);
        const float m = em.emission.maxCoeff();
        if (m > 0) set_emission(material, w, em.emission / m, m);
        const int mat = add_material(w, std::move(material));
        const GltfVertices v = to_gltf_vertices(em.mesh, false);
        w.add_triangle_mesh(em.name, v.positions, v.normals, {}, v.uvs, em.mesh.triangles, mat);
        ++report.emitters;
    }
    for (const auto& c : options.cameras) {
        const GltfCameraPose pose = gltf_camera_pose(c);
        const float aspect = c.height > 0 ? float(c.width) / float(c.height) : 1.0f;
        w.add_perspective_camera(c.name, pose.translation, pose.rotation, radians(c.fov_deg), aspect, kCameraZNear);
        ++report.cameras;
    }
    report.bytes = w.write();
    progress.finish(fmt::format("{} objects, {} emitters, {} cameras, {} bytes", report.objects.size(), report.emitters, report.cameras,
                                report.bytes));
    return report;
}

GltfExportReport export_package_gltf(const PackageManifest& package, const fs::path& output, const GltfExportOptions& options) {
    std::vector<GltfObjectInput> objects;
    for (const auto& ob : package.objects) {
        GltfObjectInput in;
        in.name = ob.name;
        in.mesh = load_mesh(ob.mesh);
        in.slfc = read_slfc(ob.slfc);
        in.albedo_detail = ob.albedo_detail;
        in.albedo_side = ob.albedo_side;
        if (ob.planar_mirror) in.added_radiance = ob.material.mirror * ob.planar_mirror->mean_reflected;
        if (ob.mirror_probe) in.added_radiance = ob.material.mirror * ob.mirror_probe->mean_reflected;
        objects.push_back(std::move(in));
    }
    std::vector<GltfEmitterInput> emitters;
    for (const auto& s : package.surfaces) emitters.push_back({s.name, load_mesh(s.mesh), s.emission});
    for (const auto& l : package.lights) emitters.push_back({l.name, make_quad_mesh(l.corner, l.edge_u, l.edge_v), l.radiance});
    GltfExportOptions with_cameras = options;
    with_cameras.cameras.insert(with_cameras.cameras.end(), package.cameras.begin(), package.cameras.end());
    return export_gltf(objects, emitters, output, with_cameras);
}

}  // namespace slf
