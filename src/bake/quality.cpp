#include "slf/bake/quality.h"

#include "slf/core/error.h"

namespace slf {

Quality parse_quality(const std::string& name, const std::string& where) {
    if (name == "preview") return Quality::Preview;
    if (name == "final") return Quality::Final;
    throw Error(where, "preview or final", "'" + name + "'");
}

const char* to_string(Quality q) { return q == Quality::Preview ? "preview" : "final"; }

BakePreset bake_preset(Quality q) { return q == Quality::Preview ? BakePreset{128, 8, "hemicube:8"} : BakePreset{512, 16, "hemicube"}; }

ScenePreset scene_preset(Quality q) {
    return q == Quality::Preview ? ScenePreset{16, 16, 256, DirectionSet::parabolic(8), DirectionSet::hemicube(8), 4, 2, 32, 4}
                                 : ScenePreset{64, 32, 2048, DirectionSet::parabolic(8), DirectionSet::hemicube(16), 64, 16, 128, 4};
}

}  // namespace slf
