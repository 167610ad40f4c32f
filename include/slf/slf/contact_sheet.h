// Contact sheets: a grid of view slices of an SLF (one atlas image per direction), tone-mapped
// and labelled with their directions -- the paper's "five slices of the seat cushion SLF".
#pragma once

#include "slf/core/image.h"
#include "slf/slf/surface_light_field.h"

#include <optional>
#include <vector>

namespace slf {

struct ContactSheetOptions {
    std::size_t count = 0;                // slices to show, spread over the set (0: all, at most kMaxSlices)
    std::vector<std::size_t> directions;  // explicit direction indices (overrides count)
    int tile = 192;                       // longest side of a slice, in pixels
    std::optional<float> exposure_ev;     // none: the 99th luminance percentile maps to 0.9
    int columns = 0;                      // 0: about square
    static constexpr std::size_t kMaxSlices = 64;
};

// Which direction indices a sheet shows (in-domain directions only, evenly spread).
std::vector<std::size_t> contact_sheet_directions(const SurfaceLightField& slf, const ContactSheetOptions& options);

Image8 make_contact_sheet(const SurfaceLightField& slf, const ContactSheetOptions& options = {});

}  // namespace slf
