#include "slf/render/render_settings.h"

#include "slf/core/error.h"

namespace slf {

SpatialFilter parse_spatial_filter(const std::string& name, const std::string& where) {
    if (name == "nearest") return SpatialFilter::Nearest;
    if (name == "bilinear") return SpatialFilter::Bilinear;
    if (name == "trilinear") return SpatialFilter::Trilinear;
    throw Error(where, "nearest, bilinear or trilinear", "'" + name + "'");
}

std::string to_string(SpatialFilter f) {
    switch (f) {
    case SpatialFilter::Nearest: return "nearest";
    case SpatialFilter::Bilinear: return "bilinear";
    case SpatialFilter::Trilinear: return "trilinear";
    }
    return "?";
}

DebugView parse_debug_view(const std::string& name, const std::string& where) {
    if (name == "radiance") return DebugView::Radiance;
    if (name == "clusters") return DebugView::Clusters;
    if (name == "levels") return DebugView::Levels;
    throw Error(where, "radiance, clusters or levels", "'" + name + "'");
}

std::string to_string(DebugView v) {
    switch (v) {
    case DebugView::Radiance: return "radiance";
    case DebugView::Clusters: return "clusters";
    case DebugView::Levels: return "levels";
    }
    return "?";
}

ShadingSpace parse_shading_space(const std::string& name, const std::string& where) {
    if (name == "texel") return ShadingSpace::Texel;
    if (name == "fragment") return ShadingSpace::Fragment;
    throw Error(where, "texel or fragment", "'" + name + "'");
}

std::string to_string(ShadingSpace s) {
    switch (s) {
    case ShadingSpace::Texel: return "texel";
    case ShadingSpace::Fragment: return "fragment";
    }
    return "?";
}

TexelPassKind parse_texel_pass(const std::string& name, const std::string& where) {
    if (name == "compute") return TexelPassKind::Compute;
    if (name == "raster") return TexelPassKind::Raster;
    throw Error(where, "compute or raster", "'" + name + "'");
}

std::string to_string(TexelPassKind k) {
    switch (k) {
    case TexelPassKind::Compute: return "compute";
    case TexelPassKind::Raster: return "raster";
    }
    return "?";
}

AlbedoDetail parse_albedo_detail(const std::string& name, const std::string& where) {
    if (name == "full") return AlbedoDetail::Full;
    if (name == "none") return AlbedoDetail::None;
    throw Error(where, "full or none", "'" + name + "'");
}

std::string to_string(AlbedoDetail a) {
    switch (a) {
    case AlbedoDetail::Full: return "full";
    case AlbedoDetail::None: return "none";
    }
    return "?";
}

}  // namespace slf
