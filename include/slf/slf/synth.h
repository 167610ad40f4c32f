// Analytic surface light fields with exactly known radiance, for tests and the demo.
//
// The object is a unit cube-sphere: six equal-angle cube-map faces projected on the unit sphere,
// each a chart of a 3 x 2 atlas with a gutter (docs/conventions.md, "Synthetic SLF"). It wears a
// spatially varying Lambert + GGX material (albedo checker, roughness varying with height) and is
// lit by directional lights plus a diffuse-only ambient term. The object is convex, so nothing
// is shadowed and the outgoing radiance has a closed form:
//   Lo(x, wo) = albedo(x) * La + sum_l f(x, wl, wo) * El * max(0, n . wl),
//   f = albedo / pi + D_GGX * V_SmithGGXCorrelated * F_Schlick(F0 = 0.04)
// (B. Walter et al. 2007, "Microfacet Models for Refraction through Rough Surfaces"; E. Heitz
// 2014, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs").
#pragma once

#include "slf/directions/frame.h"
#include "slf/slf/surface_light_field.h"

#include <array>
#include <filesystem>
#include <optional>
#include <vector>

namespace slf {

struct TriangleMesh {
    std::vector<Vec3f> positions;
    std::vector<Vec3f> normals;
    std::vector<Vec2f> uvs;                               // atlas coordinates, conventions as SurfaceLightField
    std::vector<std::array<std::uint32_t, 3>> triangles;  // indices into all three arrays
};

// Writes a Wavefront OBJ with v, vt, vn and f v/vt/vn lines, atomically.
void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh);

struct SurfacePoint {
    Vec3f position;
    Frame frame;
    int chart = -1;
};

class SynthObject {
public:
    struct DirectionalLight {
        Vec3f direction;   // towards the light, world space
        Vec3f irradiance;  // at normal incidence
    };

    SynthObject();

    // The surface point a texel centre maps to, or nothing in the gutter.
    std::optional<SurfacePoint> surface_at(const Vec2f& uv) const;
    // Exact outgoing radiance towards dir_local (in the point's frame, z >= 0).
    Vec3f radiance(const SurfacePoint& p, const Vec3f& dir_local) const;

    Vec3f albedo(const Vec3f& position) const;
    float roughness(const Vec3f& position) const;  // GGX alpha
    const std::vector<DirectionalLight>& lights() const { return m_lights; }
    const Vec3f& ambient() const { return m_ambient; }

    // The SLF of this object on a width x height atlas over `directions`.
    SurfaceLightField make_slf(int width, int height, const DirectionSet& directions) const;
    // The mesh its atlas covers: `resolution` x `resolution` quads per face.
    TriangleMesh make_mesh(int resolution = 24) const;

    // Gutter between charts, as a fraction of a chart cell on each side.
    static constexpr float kGutter = 0.06f;

private:
    std::vector<DirectionalLight> m_lights;
    Vec3f m_ambient;
};

}  // namespace slf
