// Import of BTFs distributed as folders of per-(light, view) images named by their angles, as
// the Bonn BTF database ships its UBO2003 materials (81 x 81 directions; G. Mueller et al. 2005,
// "Acquisition, Synthesis and Rendering of Bidirectional Texture Functions").
//
// File names carry the angles in degrees, light first:
//   tl<THETA_L>_pl<PHI_L>_tv<THETA_V>_pv<PHI_V>.<ext>      e.g. tl015_pl060_tv030_pv120.exr
// (integers or decimals; extensions .exr, .png, .jpg/.jpeg; PNG/JPEG are sRGB-decoded to linear
// and divided by 255). Other files are ignored. Every image must have the same size; the set of
// light (and of view) directions must be complete: each light with every view. Directions that
// form a named set (ubo81, ...) are stored as that set; otherwise as an explicit set in file
// order sorted by (theta, phi). Values are taken as the apparent BRDF up to `scale`.
#pragma once

#include "slf/material/btf.h"

#include <filesystem>

namespace slf {

struct UboImportOptions {
    float scale = 1.0f;  // multiplies every value
    int max_side = 0;    // > 0: box-downsample images whose side exceeds it
};

Btf import_ubo_folder(const std::filesystem::path& dir, const UboImportOptions& options = {});

// The file name of one (light, view) pair in the folder naming above (integer degrees when
// the angles are whole, else one decimal).
std::string ubo_file_name(const Vec3f& light_local, const Vec3f& view_local, const std::string& extension);

}  // namespace slf
