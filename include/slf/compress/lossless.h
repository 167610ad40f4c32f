// A raw SLF in the .slfc's form with nothing lost: one cluster per texel of every spatial level
// and no components, each cluster's mean the texel's own parabolic map. Its levels are the
// compressor's (downsample_level: averages of the valid level-0 texels under each texel; the same
// gutter dilation), so a renderer that draws it differs from drawing a compressed .slfc only by
// the compression. For the CPU reference renderer (slf fidelity's stages): a GPU cannot bind a
// layer per texel, and the file would be larger than the raw SLF.
#pragma once

#include "slf/compress/compressed_slf.h"

namespace slf {

// `slf` must be on DirectionSet::parabolic(N) (the map the renderer filters; resample first).
// levels: 0 for the full chain down to 1 x 1; gutter_rings as CompressOptions::gutter_rings.
CompressedSlf lossless_compressed(const SurfaceLightField& slf, int levels = 0, int gutter_rings = 2);

}  // namespace slf
