// The error budget by successive substitution: a list of images, each adding one approximation
// to the previous one, compared with the reference in turn; a stage's share is the growth of the
// noise-removed relative RMSE (metrics.h) when it is substituted in, so the shares telescope to
// the last image's error.
#pragma once

#include "slf/fidelity/metrics.h"

#include <string>
#include <vector>

namespace slf {

struct BudgetStage {
    std::string key, title;
    const RgbaImage* image = nullptr;
    double removed_sq = 0;  // noise variance removed besides the reference's (two_seed_noise())
};

struct BudgetEntry {
    FidelityMetrics metrics;         // the stage's image against the reference
    double added_relative_rmse = 0;  // its share: metrics.rel_rmse_denoised minus the previous stage's
};

// Each stage's image against `ref` (compare(): `ref_lab`, `mask`, `ev` as there), with the
// reference's noise `reference_noise_sq` plus the stage's own removed; one entry per stage.
std::vector<BudgetEntry> error_budget(const std::vector<BudgetStage>& stages, const RgbaImage& ref, const std::vector<Vec3d>& ref_lab,
                                      const std::vector<std::uint8_t>& mask, float ev, double reference_noise_sq);

}  // namespace slf
