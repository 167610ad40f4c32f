// Error metrics of a compressed SLF against its reference, over valid texels and in-disk
// directions (the values that carry weight in the fit), and per-view error heat maps.
//
//   relative RMS  ||X - X'||_F / ||X||_F: every (texel, in-disk direction, channel) weighs the
//                 same, as in the fit -- on a parabolic map the texels near the rim stand for
//                 less solid angle than those near the pole (about 1/4 at the rim)
//   relative RMS, solid-angle weighted
//                 sqrt(sum omega_d (x - x')^2 / sum omega_d x^2): each direction weighted by the
//                 solid angle it stands for, i.e. the L2 error of the radiance over the
//                 hemisphere (the integral a path tracer's estimate converges to)
//   PSNR          20 log10(p / RMSE), p = the 99.9th percentile of the reference values (HDR
//                 data has no fixed peak; the percentile ignores a few highlights)
//   max error     max |x - x'|
//   bytes         payload (what the renderer uploads), the .slfc file, the raw SLF as
//                 uncompressed HALF (W H D 3 * 2) and as a ZIP-compressed HALF OpenEXR
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/core/image.h"

#include <filesystem>
#include <string>
#include <vector>

namespace slf {

inline constexpr double kPsnrPercentile = 0.999;

struct Metrics {
    std::size_t values = 0;  // compared values: valid texels x in-disk directions x 3
    double relative_rms = 0, relative_rms_solid_angle = 0, rmse = 0, psnr_db = 0, max_error = 0, peak = 0;
    std::uint64_t payload_bytes = 0, file_bytes = 0, raw_half_bytes = 0, zip_half_bytes = 0, raw_float_bytes = 0;
    double ratio_raw_half() const { return file_bytes ? double(raw_half_bytes) / double(file_bytes) : 0.0; }
    double ratio_zip_half() const { return file_bytes ? double(zip_half_bytes) / double(file_bytes) : 0.0; }
};

// `reference` must be over the compressed SLF's directions (resample it first) and atlas size.
// file_bytes and zip_half_bytes are left 0 (filled in by the caller who knows the files).
Metrics compute_metrics(const SurfaceLightField& reference, const CompressedSlf& compressed, int level = 0);
// Two raw SLFs of the same size and directions (resample first): payload and file bytes 0.
Metrics compute_metrics(const SurfaceLightField& reference, const SurfaceLightField& actual);

// Exact q-quantile (0..1) of the values of valid texels and in-domain directions.
float value_percentile(const SurfaceLightField& slf, double q);

// Bytes of `slf` as a ZIP-compressed HALF OpenEXR (written to a temporary file and removed).
std::uint64_t zip_half_exr_bytes(const SurfaceLightField& slf);

// Per-view error heat maps: DIR/error_view_NNN.png for every in-disk direction and
// DIR/error_all.png (RMS over in-disk directions); per texel the RMS over RGB of the error,
// colour-mapped from 0 to the 99th percentile of the per-texel, per-view errors (labelled in the
// legend), invalid texels grey. Returns the written paths.
std::vector<std::filesystem::path> write_error_heat_maps(const SurfaceLightField& reference, const CompressedSlf& compressed,
                                                         const std::filesystem::path& dir);

// The colour map (black -> purple -> red -> yellow -> white) at x in [0, 1].
Rgb8 heat_colour(float x);

}  // namespace slf
