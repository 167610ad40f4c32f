// Rate-distortion study: local PCA over a grid of (C, K), global PCA over K and VQ over C, each
// compressed at level 0 only and measured by relative RMS error against payload bytes; local
// PCA points are compared with PCA and VQ at matched bytes (log-log interpolation along their
// curves). Results as a Markdown table, JSON and a PNG plot of error against bytes.
#pragma once

#include "slf/compress/compressor.h"
#include "slf/compress/metrics.h"
#include "slf/core/image.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace slf {

struct RdOptions {
    std::vector<int> local_pca_clusters{8, 32, 128};
    std::vector<int> local_pca_components{1, 2, 4, 8};
    std::vector<int> pca_components{1, 2, 4, 8, 16, 32};
    std::vector<int> vq_clusters{16, 64, 256, 1024};
    WeightEncoding encoding = WeightEncoding::Half;
    std::uint64_t seed = 1;
    int max_iterations = 30;
    double tolerance = 1e-3;
    int map_side = 8;
};

struct RdPoint {
    CompressionMethod method = CompressionMethod::LocalPca;
    int clusters = 0, components = 0;
    std::uint64_t payload_bytes = 0;
    double relative_rms = 0, psnr_db = 0, max_error = 0, seconds = 0;
    int iterations = 0;
    // Local PCA only: PCA's and VQ's relative RMS at the same payload bytes (interpolated; none
    // outside their measured range).
    std::optional<double> pca_at_bytes, vq_at_bytes;
};

struct RdStudy {
    int width = 0, height = 0;
    std::size_t valid_texels = 0;
    std::uint64_t raw_half_bytes = 0;
    std::vector<RdPoint> points;
    std::vector<std::string> skipped;  // configurations the data cannot take, and why
};

// Runs every configuration (in the order: local PCA, PCA, VQ). on_point is called after each.
RdStudy run_rd_study(const SurfaceLightField& slf, const RdOptions& options, const std::function<void(const RdPoint&)>& on_point = {});

// Relative RMS of `method` at `bytes`, interpolated linearly in log(bytes)-log(error) between
// the two nearest measured points; none outside the measured range.
std::optional<double> error_at_bytes(const RdStudy& study, CompressionMethod method, std::uint64_t bytes);

std::string rd_markdown(const RdStudy& study);
nlohmann::json rd_json(const RdStudy& study);
Image8 rd_plot(const RdStudy& study);

// Draws a line of `thickness` pixels (clipped).
void draw_line(Image8& img, int x0, int y0, int x1, int y1, Rgb8 colour, int thickness = 1);

}  // namespace slf
