// The error budget by successive substitution (budget.h).
#include "slf/fidelity/budget.h"

#include "slf/core/error.h"

namespace slf {

std::vector<BudgetEntry> error_budget(const std::vector<BudgetStage>& stages, const RgbaImage& ref, const std::vector<Vec3d>& ref_lab,
                                      const std::vector<std::uint8_t>& mask, float ev, double reference_noise_sq) {
    std::vector<BudgetEntry> entries;
    double previous = 0;
    for (const BudgetStage& st : stages) {
        SLF_CHECK(st.image, "a stage with an image");
        BudgetEntry e;
        e.metrics = compare(*st.image, ref, ref_lab, mask, ev, reference_noise_sq + st.removed_sq);
        e.added_relative_rmse = e.metrics.rel_rmse_denoised - previous;
        previous = e.metrics.rel_rmse_denoised;
        entries.push_back(e);
    }
    return entries;
}

}  // namespace slf
