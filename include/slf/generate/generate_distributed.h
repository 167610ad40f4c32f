// generate() over the processes of dist::world() (slf/dist/dist.h): the fixed texel shards of
// kGenerateShardTexels (generator.h) split over the ranks with dist::split, each rank computing
// its own, every shard sent to the root as one message (its index, then its values). Collective.
// The root's result is bit-identical to generate() in one process, for any process count; the
// other ranks' results hold only their own shards. One process: generate() itself.
#pragma once

#include "slf/generate/generator.h"

namespace slf {

SurfaceLightField generate_distributed(const SurfaceLightField& li, const Btf& btf, const BasisSpec& basis, const DirectionSet& views,
                                       const GenerateOptions& options = {}, GenerateStats* stats = nullptr,
                                       const std::string& where = "BTF");

}  // namespace slf
