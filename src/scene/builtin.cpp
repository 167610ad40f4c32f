#include "slf/scene/builtin.h"

#include "slf/core/error.h"
#include "slf/scene/atlas.h"

#include <cmath>

namespace slf {

namespace {

constexpr double kFiniteDifference = 1e-4;  // chart units, for analytic normals and tangents

// The cushion's top half as a function of chart coordinates (a, b) in the superellipse
// |a|^p + |b|^p <= 1. The generalised radius r in [0, 1] is split at r0: inside, a flat top
// (footprint radius rho = k r) raised by a bulge with zero slope at r0; outside, a quarter
// circle profile (angle psi) down to the equator z = 0, where the tangent is vertical so the
// mirrored bottom half joins it smoothly. r0 is chosen so that d rho / dr is continuous.
struct CushionProfile {
    CushionShape s;
    double rho0, r0, k;

    explicit CushionProfile(const CushionShape& shape) : s(shape) {
        double rim = s.half_thickness / (0.5 * (s.half_x + s.half_y));
        rho0 = 1.0 - rim;
        r0 = 2 * rho0 / (kPiD * (1 - rho0) + 2 * rho0);
        k = rho0 / r0;
    }

    Vec3d top(double a, double b) const {
        double p = s.superellipse;
        double r = std::pow(std::pow(std::abs(a), p) + std::pow(std::abs(b), p), 1.0 / p);
        double rho, z;
        if (r <= r0) {
            rho = k * r;
            double q = 1 - (r / r0) * (r / r0);
            z = s.half_thickness + s.bulge * q * q;
        } else {
            double psi = (r - r0) / (1 - r0) * kPiD / 2;
            rho = rho0 + (1 - rho0) * std::sin(psi);
            z = s.half_thickness * std::cos(psi);
        }
        double ex = r > 0 ? a / r : 0, ey = r > 0 ? b / r : 0;
        return {s.half_x * rho * ex, s.half_y * rho * ey, z};
    }
    Vec3d point(int chart, double a, double b) const {
        Vec3d p = top(a, b);
        return chart == 0 ? p : Vec3d(-p.x(), p.y(), -p.z());
    }
};

// Unit superellipse point at angle theta.
Vec2d superellipse(double theta, double p) {
    double c = std::cos(theta), s = std::sin(theta);
    return {std::copysign(std::pow(std::abs(c), 2 / p), c), std::copysign(std::pow(std::abs(s), 2 / p), s)};
}

// Cube-sphere faces: outward normal n and in-chart axes (u, v) with u x v = n.
struct CubeFace {
    Vec3d n, u, v;
};
const CubeFace kCubeFaces[6] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                                {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                                {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}};

Vec3d cube_sphere_point(int f, double a, double b) {
    const CubeFace& face = kCubeFaces[f];
    double x = std::tan(kPiD / 4 * (2 * a - 1)), y = std::tan(kPiD / 4 * (2 * b - 1));
    return (face.n + x * face.u + y * face.v).normalized();
}

}  // namespace

Mesh make_cushion_mesh(const CushionShape& shape) {
    SLF_CHECK(shape.rings >= 2 && shape.segments >= 8);
    CushionProfile profile(shape);
    Mesh mesh;
    const double h = kFiniteDifference;
    for (int chart = 0; chart < 2; ++chart) {
        const float u0 = kAtlasGutter, du = 1 - 2 * kAtlasGutter;
        const float v0 = 0.5f * chart + kAtlasGutter, dv = 0.5f - 2 * kAtlasGutter;
        auto add_vertex = [&](double a, double b) {
            Vec3d p = profile.point(chart, a, b);
            Vec3d pa = profile.point(chart, a + h, b) - profile.point(chart, a - h, b);
            Vec3d pb = profile.point(chart, a, b + h) - profile.point(chart, a, b - h);
            Vec3d n = pa.cross(pb).normalized();
            Vec3d t = (pa - n * n.dot(pa)).normalized();
            mesh.positions.push_back(p.cast<float>());
            mesh.normals.push_back(n.cast<float>());
            mesh.tangents.push_back(t.cast<float>());
            mesh.uvs.emplace_back(static_cast<float>(u0 + (a + 1) / 2 * du), static_cast<float>(v0 + (b + 1) / 2 * dv));
            return static_cast<std::uint32_t>(mesh.positions.size() - 1);
        };
        const std::uint32_t centre = add_vertex(0, 0);
        const auto first = static_cast<std::uint32_t>(mesh.positions.size());
        for (int j = 1; j <= shape.rings; ++j)
            for (int k = 0; k < shape.segments; ++k) {
                Vec2d e = superellipse(2 * kPiD * k / shape.segments, shape.superellipse);
                double r = static_cast<double>(j) / shape.rings;
                add_vertex(r * e.x(), r * e.y());
            }
        auto at = [&](int j, int k) {  // j >= 1
            return first + static_cast<std::uint32_t>((j - 1) * shape.segments + (k % shape.segments));
        };
        for (int k = 0; k < shape.segments; ++k) mesh.triangles.push_back({centre, at(1, k), at(1, k + 1)});
        for (int j = 1; j < shape.rings; ++j)
            for (int k = 0; k < shape.segments; ++k) {
                mesh.triangles.push_back({at(j, k), at(j + 1, k), at(j + 1, k + 1)});
                mesh.triangles.push_back({at(j, k), at(j + 1, k + 1), at(j, k + 1)});
            }
    }
    return mesh;
}

Mesh make_sphere_mesh(int resolution) {
    SLF_CHECK(resolution >= 1);
    Mesh mesh;
    const double h = kFiniteDifference;
    for (int f = 0; f < 6; ++f) {
        int cx = f % 3, cy = f / 3;
        const float cw = 1.0f / 3, ch = 0.5f;
        const float u0 = cx * cw + kAtlasGutter, du = cw - 2 * kAtlasGutter;
        const float v0 = cy * ch + kAtlasGutter, dv = ch - 2 * kAtlasGutter;
        auto base = static_cast<std::uint32_t>(mesh.positions.size());
        for (int j = 0; j <= resolution; ++j)
            for (int i = 0; i <= resolution; ++i) {
                double a = double(i) / resolution, b = double(j) / resolution;
                Vec3d p = cube_sphere_point(f, a, b);
                Vec3d pa = cube_sphere_point(f, a + h, b) - cube_sphere_point(f, a - h, b);
                mesh.positions.push_back(p.cast<float>());
                mesh.normals.push_back(p.cast<float>());
                mesh.tangents.push_back((pa - p * p.dot(pa)).normalized().cast<float>());
                mesh.uvs.emplace_back(static_cast<float>(u0 + a * du), static_cast<float>(v0 + b * dv));
            }
        auto at = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (resolution + 1) + i); };
        for (int j = 0; j < resolution; ++j)
            for (int i = 0; i < resolution; ++i) {
                mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
                mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
            }
    }
    return mesh;
}

Scene make_cushion_box() {
    Scene scene;
    scene.name = "cushion-box";
    scene.object.name = "cushion";
    scene.object.mesh = make_cushion_mesh();
    transform_mesh(scene.object.mesh, Transform::from_trs({0, 0, 0.55f}, {0, 0, 0}, {1, 1, 1}));
    scene.object.material.diffuse = Vec3f(0.7f, 0.65f, 0.55f);  // light synthetic leather

    // The room: 3 x 3 x 2.4 m, faces pointing inwards.
    const Vec3f lo(-1.5f, -1.5f, 0), hi(1.5f, 1.5f, 2.4f);
    for (auto& face : make_box_faces(lo, hi, true)) {
        Surface s;
        s.name = "room" + face.name;
        s.mesh = std::move(face.mesh);
        if (face.name == "-x") s.material.diffuse = Vec3f(0.63f, 0.09f, 0.07f);       // red
        else if (face.name == "+x") s.material.diffuse = Vec3f(0.12f, 0.48f, 0.11f);  // green
        else if (face.name == "+y") s.material.diffuse = Vec3f(0.72f, 0.72f, 0.70f), s.material.mirror = 0.5f;
        else if (face.name == "-y") s.material.diffuse = Vec3f(0.72f, 0.72f, 0.70f), s.material.mirror = 0.3f;
        else if (face.name == "-z") s.material.diffuse = Vec3f(0.50f, 0.46f, 0.42f);  // floor
        else s.material.diffuse = Vec3f(0.78f, 0.78f, 0.78f);                         // ceiling
        scene.surfaces.push_back(std::move(s));
    }
    // A pedestal under the cushion (1 cm gap), faces pointing outwards.
    for (auto& face : make_box_faces(Vec3f(-0.2f, -0.12f, 0), Vec3f(0.2f, 0.12f, 0.47f), false)) {
        if (face.name == "-z") continue;  // on the floor
        Surface s;
        s.name = "pedestal" + face.name;
        s.mesh = std::move(face.mesh);
        s.material.diffuse = Vec3f(0.3f, 0.3f, 0.32f);
        scene.surfaces.push_back(std::move(s));
    }
    QuadLight light;
    light.name = "ceiling";
    light.corner = Vec3f(-0.4f, -0.4f, 2.39f);
    light.edge_u = Vec3f(0, 0.8f, 0);
    light.edge_v = Vec3f(0.8f, 0, 0);
    light.radiance = Vec3f(14.0f, 12.5f, 10.0f);
    scene.lights.push_back(light);
    scene.cameras.push_back({"overview", {0.0f, -1.45f, 1.35f}, {0, 0, 0.6f}, {0, 0, 1}, 62, 320, 240});
    scene.cameras.push_back({"closeup", {0.55f, -0.75f, 0.95f}, {0, 0, 0.57f}, {0, 0, 1}, 42, 320, 240});
    validate_atlas(scene.object.mesh, "cushion-box: object");
    scene.objects = {SlfObject{scene.object, {}, 1, 0}};
    return scene;
}

Scene make_sphere_box() {
    Scene scene = make_cushion_box();
    scene.name = "sphere-box";
    scene.object.name = "sphere";
    scene.object.mesh = make_sphere_mesh();
    transform_mesh(scene.object.mesh, Transform::from_trs({0, 0, 0.72f}, {0, 0, 0}, {0.25f, 0.25f, 0.25f}));
    scene.object.material = SurfaceMaterial{};
    scene.object.material.diffuse = Vec3f::Constant(0.6f);
    validate_atlas(scene.object.mesh, "sphere-box: object");
    scene.objects = {SlfObject{scene.object, {}, 1, 0}};
    return scene;
}

Scene make_cushion_room() {
    Scene scene = make_cushion_box();
    scene.name = "cushion-room";
    // Every surface of the room carries an SLF: the walls, floor, ceiling and pedestal join the
    // cushion as objects (their quads' uvs span [0, 1]^2: valid atlases).
    for (auto& s : scene.surfaces) scene.objects.push_back(SlfObject{std::move(s), {}, 1, 0});
    scene.surfaces.clear();
    scene.cameras.push_back({"corner", {1.2f, -1.25f, 1.9f}, {-0.3f, 0.4f, 0.5f}, {0, 0, 1}, 70, 320, 240});
    return scene;
}

Scene make_sphere_furnace(float albedo, float environment) {
    Scene scene;
    scene.name = "sphere-furnace";
    scene.object.name = "sphere";
    scene.object.mesh = make_sphere_mesh();
    scene.object.material.diffuse = Vec3f::Constant(albedo);
    scene.environment.radiance = Vec3f::Constant(environment);
    scene.cameras.push_back({"front", {0, -4, 0}, {0, 0, 0}, {0, 0, 1}, 40, 160, 160});
    scene.objects = {SlfObject{scene.object, {}, 1, 0}};
    return scene;
}

std::vector<std::string> builtin_scene_names() { return {"cushion-box", "cushion-room", "sphere-box", "sphere-furnace"}; }

Scene builtin_scene(const std::string& name) {
    if (name == "cushion-box") return make_cushion_box();
    if (name == "cushion-room") return make_cushion_room();
    if (name == "sphere-box") return make_sphere_box();
    if (name == "sphere-furnace") return make_sphere_furnace();
    throw Error("scene", "a built-in scene (cushion-box, cushion-room, sphere-box, sphere-furnace) or a scene file",
                fmt::format("'{}'", name));
}

}  // namespace slf
