// The bake towards the camera (eye_bake.h).
#include "slf/fidelity/eye_bake.h"

#include "slf/bake/path_tracer.h"
#include "slf/bake/random.h"
#include "slf/compress/compressor.h"
#include "slf/core/parallel.h"
#include "slf/scene/atlas.h"

#include <algorithm>
#include <numeric>

namespace slf {

std::vector<Vec3f> EyeBake::dilated(int rings) const {
    CompressedLevel level;  // each texel its own "cluster": dilation copies the index
    level.width = level.height = side;
    level.cluster.resize(radiance.size());
    std::iota(level.cluster.begin(), level.cluster.end(), 0u);
    level.valid = valid;
    dilate_level(level, 0, rings);
    std::vector<Vec3f> v(radiance.size());
    for (size_t t = 0; t < v.size(); ++t) v[t] = radiance[level.cluster[t]];
    return v;
}

EyeBake bake_towards_eye(const Scene& scene, const Btf& btf, float uv_scale, const Vec3f& eye, int side, int spp, std::uint64_t seed) {
    const AtlasSampling atlas = sample_atlas(scene.object.mesh, side, side, scene.name + ": object");
    PathTracerOptions po;
    po.object_material = scene.object.material;
    po.object_material.emission = Vec3f::Zero();
    po.object_material.mirror = 0;
    po.object_btf = &btf;
    po.btf_uv_scale = uv_scale;
    const PathTracer tracer(scene, po);
    EyeBake e;
    e.side = side;
    e.radiance.assign(static_cast<size_t>(side) * side, Vec3f::Zero());
    e.valid = atlas.valid;
    constexpr std::uint64_t kStream = 0x657965;  // "eye": streams apart from the SLF bakes'
    parallel_for(static_cast<size_t>(side), 1, [&](size_t y0, size_t y1) {
        RayCount rc;
        for (size_t y = y0; y < y1; ++y)
            for (int x = 0; x < side; ++x) {
                const size_t t = y * static_cast<size_t>(side) + static_cast<size_t>(x);
                if (!atlas.valid[t]) continue;
                const AtlasTexel& texel = atlas.texels[t];
                Vec3f local = texel.frame.to_local((eye - texel.position).normalized());
                local.z() = std::max(local.z(), 1e-3f);  // seen from below: not drawn (masked)
                const Vec3f wo = texel.frame.to_world(local.normalized());
                const float u = uv_scale * (static_cast<float>(x) + 0.5f) / static_cast<float>(side);
                const float v = uv_scale * (static_cast<float>(y) + 0.5f) / static_cast<float>(side);
                Pcg32 rng(stream_key(seed, t, kStream));
                Vec3f sum = Vec3f::Zero();
                for (int s = 0; s < spp; ++s) {
                    const float xi_u = rng.next(), xi_v = rng.next();
                    sum += tracer.outgoing(texel, btf.texel_at_stochastic(u, v, xi_u, xi_v), wo, rng, rc);
                }
                e.radiance[t] = sum / static_cast<float>(spp);
            }
    });
    return e;
}

}  // namespace slf
