// Outgoing surface light fields from an incoming SLF and a BTF -- the material swap:
//   Lo(x, wo) = integral over the hemisphere of f*_x(wi, wo) Li(x, wi) dwi
// with f* the BTF's apparent BRDF at the texel's BTF spatial texel. Three bases share one
// interface (docs/conventions.md, "Spherical harmonics and wavelets"):
//   naive       quadrature over Li's directions: Lo = sum_d f*(wd, wo) Li(wd) solid_angle(d) --
//               the reference;
//   sh:ORDER    real spherical harmonics, ORDER^2 coefficients (ORDER 1 .. 20): Li projected per
//               texel in its local frame, the BTF per (spatial texel, view direction);
//   wavelet:K   Haar wavelets on the equal-area hemisphere square (hemisphere_haar.h) with
//               non-linear approximation: the K largest coefficients of Li per texel (K = 0 or
//               "wavelet:all": every coefficient, which equals naive exactly);
//   lights      the BTF's own light directions: the BTF is known only at its L measured light
//               directions and interpolated between them (Resampler, cosine weighting), so
//               f*(wi) = sum_l r_l(wi) f*_l and the integral is exactly sum_l f*_l c_l with
//               c_l = sum_d r_l(wd) Li(wd) solid_angle(d), Li's projection on the interpolation
//               kernels. The same number as naive (up to float rounding) at L instead of D
//               coefficients (ubo81: 81 instead of hemicube's 768). Exact for that BTF's light
//               set only: the basis carries the set.
// Each basis projects Li once per scene (project_incoming) and the BTF once per material
// (project_btf); a swap then pays only convolve(): per texel, Lo coefficients in the output view
// directions = transfer matrix of its BTF spatial texel (V x K per channel) x Li coefficients.
// Texels sharing a BTF spatial texel are batched into one GEMM (Eigen).
//
// P.-P. Sloan, J. Kautz and J. Snyder, 2002, "Precomputed Radiance Transfer for Real-Time
// Rendering in Dynamic, Low-Frequency Lighting Environments"; R. Ramamoorthi and P. Hanrahan,
// 2001, "An Efficient Representation for Irradiance Environment Maps"; R. Ng, R. Ramamoorthi
// and P. Hanrahan, 2003, "All-Frequency Shadows Using Non-linear Wavelet Lighting
// Approximation"; G. Mueller et al., 2005, "Acquisition, Synthesis and Rendering of
// Bidirectional Texture Functions".
//
// The BTF tile is repeated over the atlas: atlas texel (x, y) reads the tile at coordinates
// (uv_scale (x + 0.5) / W, uv_scale (y + 0.5) / H), wrapped and reconstructed bilinearly
// (Btf::bilinear_texels: Lo = sum of the four neighbouring spatial texels' Lo by their weights;
// the path tracer filters the same way). When W = uv_scale x the tile width (and likewise H),
// texel centres fall on tile texel centres and each texel reads exactly one spatial texel. BTF
// directions are interpolated onto Li's directions and the output view directions (Resampler);
// every needed direction must lie within kMaxDirectionGapDeg of a BTF direction.
#pragma once

#include "slf/material/btf.h"
#include "slf/slf/surface_light_field.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace slf {

enum class BasisKind { Naive, SphericalHarmonics, Wavelet, Lights };

struct BasisSpec {
    BasisKind kind = BasisKind::Naive;
    int order = 0;         // SH order (bands 0 .. order - 1)
    int coefficients = 0;  // wavelet: kept coefficients per texel (0: all)
    DirectionSet lights;   // lights: the BTF's light directions (empty until bound to a BTF)

    // "naive", "sh:ORDER", "wavelet:K", "wavelet:all" or "lights" (unbound: generate() binds it
    // to the BTF's light set, see bound_to()); throws slf::Error(where, ...).
    static BasisSpec parse(const std::string& spec, const std::string& where = "--basis");
    static BasisSpec naive() { return {}; }
    static BasisSpec spherical_harmonics(int order) { return {BasisKind::SphericalHarmonics, order, 0, {}}; }
    static BasisSpec wavelet(int coefficients) { return {BasisKind::Wavelet, 0, coefficients, {}}; }
    static BasisSpec btf_lights(const DirectionSet& lights) { return {BasisKind::Lights, 0, 0, lights}; }
    // This basis with an unbound `lights` bound to `btf_light_set`; other bases unchanged.
    BasisSpec bound_to(const DirectionSet& btf_light_set) const;
    // "lights:<set name>" once bound; explicit sets add a hash of their directions, so that a
    // cache keyed by the name never mixes two explicit sets of the same size.
    std::string name() const;
    bool operator==(const BasisSpec&) const = default;
};

inline constexpr float kMaxDirectionGapDeg = 25.0f;
// Refused before allocating: transfer matrices larger than this (naive and wavelet transfers
// hold every incoming direction) -- use a smaller BTF tile or spherical harmonics.
inline constexpr std::uint64_t kMaxTransferBytes = std::uint64_t(3) << 30;

// Li in a basis, per texel.
class ProjectedIncoming {
public:
    BasisSpec basis;
    int width = 0, height = 0;
    DirectionSet directions;         // Li's directions
    std::vector<std::uint8_t> mask;  // valid texels
    std::size_t dense_size = 0;      // coefficients per channel of the full basis (K)
    // Dense (naive, sh, wavelet:all): coefficients[(t * 3 + c) * K + k].
    std::vector<float> dense;
    // Sparse (wavelet:K): per texel `kept` entries: index[t * kept + j] and
    // values[(t * kept + j) * 3 + c]; texels with fewer non-zero coefficients pad with value 0.
    std::size_t kept = 0;
    std::vector<std::uint32_t> index;
    std::vector<float> values;

    bool sparse() const { return kept > 0; }
    std::size_t texel_count() const { return static_cast<std::size_t>(width) * height; }
    std::uint64_t bytes() const { return dense.size() * 4 + index.size() * 4 + values.size() * 4; }
};

// The BTF in a basis: per spatial texel and channel a V x K column-major transfer matrix.
class ProjectedBtf {
public:
    BasisSpec basis;  // for wavelets, coefficients is 0 (the transfer holds every coefficient)
    int width = 0, height = 0;
    DirectionSet incoming;  // the quadrature directions (Li's) it was projected with
    DirectionSet views;     // output view directions
    std::size_t dense_size = 0;
    std::vector<float> transfer;  // [(s * 3 + c) * V * K + k * V + v]

    std::size_t texel_count() const { return static_cast<std::size_t>(width) * height; }
    const float* matrix(std::size_t s, int c) const {
        return transfer.data() + (s * 3 + static_cast<std::size_t>(c)) * views.size() * dense_size;
    }
    std::uint64_t bytes() const { return transfer.size() * 4; }
};

// The progress of a generation shared by the processes of a job (generate_distributed): a stage
// over texel shards then runs in rounds, one shard per process per round, and reports the job's
// counts. Called on the calling thread only, between parallel loops, by every process alike
// (the calls may be collective).
class GenerateProgressRelay {
public:
    virtual ~GenerateProgressRelay() = default;
    virtual std::size_t rounds(std::size_t my_shards) = 0;    // the most shards of any process
    virtual std::uint64_t job_total(std::uint64_t mine) = 0;  // a stage's total over every process
    virtual std::uint64_t job_done(std::uint64_t mine) = 0;   // a round's count over every process
};

ProjectedIncoming project_incoming(const SurfaceLightField& li, const BasisSpec& basis);
// Only the texels of shards [first_shard, last_shard) (see kGenerateShardTexels); the others'
// coefficients are zero. With a relay: shard by shard, reporting the job's progress.
ProjectedIncoming project_incoming(const SurfaceLightField& li, const BasisSpec& basis, std::size_t first_shard, std::size_t last_shard,
                                   GenerateProgressRelay* relay = nullptr);
// The k largest coefficients per texel (by |R| + |G| + |B|, ties to the lower index) of a dense
// wavelet projection.
ProjectedIncoming keep_largest(const ProjectedIncoming& dense_wavelet, std::size_t k);

// Throws slf::Error(where, ...) when the BTF lacks directions near Li's or the output views,
// or the transfer would exceed kMaxTransferBytes.
ProjectedBtf project_btf(const Btf& btf, const DirectionSet& incoming, const DirectionSet& views, const BasisSpec& basis,
                         const std::string& where = "BTF");

// Generation works in fixed shards of kGenerateShardTexels consecutive texels (texel-major
// order; the last shard may be shorter): no GEMM batch of the projection or the convolution spans
// two shards, so a run that computes any set of whole shards gets, for their texels, the bits of
// the whole run. `slf generate` under mpirun splits the shards over the ranks (dist::split).
// A multiple of the 128-texel GEMM block.
inline constexpr std::size_t kGenerateShardTexels = 65536;
inline std::size_t generate_shard_count(std::size_t texels) { return (texels + kGenerateShardTexels - 1) / kGenerateShardTexels; }

struct GenerateOptions {
    float uv_scale = 1.0f;  // BTF tile repetitions across the atlas, in u and v
    // Only the texels of shards [first_shard, last_shard) are computed (projected and convolved);
    // the others' values are zero (their validity is still Li's). Default: every shard.
    std::size_t first_shard = 0, last_shard = SIZE_MAX;
    // The job's progress when the shards are shared by processes (generate_distributed); null:
    // this process's own.
    GenerateProgressRelay* relay = nullptr;
};

struct GenerateStats {
    double seconds_project_incoming = 0, seconds_project_btf = 0, seconds_convolve = 0;
    std::size_t texels = 0;
    double multiply_adds = 0;  // of the convolution
};

// Lo over proj_btf.views; invalid texels are zero. Checks the two projections match.
SurfaceLightField convolve(const ProjectedIncoming& li, const ProjectedBtf& btf, const GenerateOptions& options = {},
                           GenerateStats* stats = nullptr);

// project_incoming + project_btf + convolve.
SurfaceLightField generate(const SurfaceLightField& li, const Btf& btf, const BasisSpec& basis, const DirectionSet& views,
                           const GenerateOptions& options = {}, GenerateStats* stats = nullptr, const std::string& where = "BTF");

// Relative RMS error sqrt(sum (a - r)^2 / sum r^2) over valid texels, in-domain directions and
// channels (weights 1). Throws slf::Error when sizes or direction sets differ.
double relative_rms_error(const SurfaceLightField& actual, const SurfaceLightField& reference);

}  // namespace slf
