#include "slf/slf/provenance.h"
#include "slf/core/hash.h"

#include "slf/core/error.h"
#include "slf/slf/exr_util.h"

#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfStringAttribute.h>

#include <cmath>
#include <cstring>

#include <fmt/format.h>

namespace slf {

namespace {

constexpr const char* kAttrKind = "slf:kind";
constexpr const char* kAttrScene = "slf:scene";
constexpr const char* kAttrSceneHash = "slf:sceneHash";
constexpr const char* kAttrMeshHash = "slf:meshHash";
constexpr const char* kAttrBtf = "slf:btf";
constexpr const char* kAttrUvScale = "slf:uvScale";
constexpr const char* kAttrSourceDirections = "slf:sourceDirectionSet";
constexpr const char* kAttrTool = "slf:tool";

std::uint32_t float_bits(float v) {
    if (v == 0.0f) v = 0.0f;  // -0 as +0
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

const char* const kKindNames[] = {"unknown", "incoming", "outgoing", "reference", "synthetic", "imported"};

}  // namespace

std::string to_string(SlfKind kind) { return kKindNames[static_cast<int>(kind)]; }

SlfKind parse_slf_kind(const std::string& name, const std::string& where) {
    for (int i = 0; i < 6; ++i)
        if (name == kKindNames[i]) return static_cast<SlfKind>(i);
    throw Error(where, "an SLF kind: unknown, incoming, outgoing, reference, synthetic or imported", fmt::format("\"{}\"", name));
}

std::string format_digest(std::uint64_t digest) { return fmt::format("fnv1a64:{:016x}", digest); }

std::string mesh_hash(const std::vector<Vec3f>& positions, const std::vector<Vec2f>& uvs,
                      const std::vector<std::array<std::uint32_t, 3>>& triangles) {
    std::uint64_t sum = 0;
    for (const auto& tri : triangles) {
        std::uint32_t bits[15] = {};
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t i = tri[c];
            const Vec3f p = i < positions.size() ? positions[i] : Vec3f::Zero();
            const Vec2f uv = i < uvs.size() ? uvs[i] : Vec2f::Zero();
            for (int k = 0; k < 3; ++k) bits[c * 5 + k] = float_bits(p[k]);
            for (int k = 0; k < 2; ++k) bits[c * 5 + 3 + k] = float_bits(uv[k]);
        }
        sum += fnv1a(kFnv1aOffset, bits, sizeof bits);
    }
    const std::uint64_t count = triangles.size();
    std::uint64_t h = fnv1a(kFnv1aOffset, &count, sizeof count);
    return format_digest(fnv1a(h, &sum, sizeof sum));
}

std::string describe(const Provenance& p) {
    std::string s = to_string(p.kind);
    if (!p.scene.empty() || !p.scene_hash.empty())
        s += fmt::format(", scene {}{}", p.scene.empty() ? "?" : p.scene, p.scene_hash.empty() ? "" : " (" + p.scene_hash + ")");
    if (!p.mesh_hash.empty()) s += ", mesh " + p.mesh_hash;
    if (!p.btf.empty()) s += ", btf " + p.btf;
    if (p.uv_scale > 0) s += fmt::format(", uv scale {}", p.uv_scale);
    if (!p.source_directions.empty()) s += ", from directions " + p.source_directions;
    if (!p.tool.empty()) s += ", written by " + p.tool;
    return s;
}

Provenance outgoing_provenance(const Provenance& incoming, const std::string& incoming_directions, const std::string& btf, float uv_scale,
                               const std::string& tool) {
    Provenance p = incoming;
    p.kind = SlfKind::Outgoing;
    p.btf = btf;
    p.uv_scale = uv_scale;
    p.source_directions = incoming_directions;
    p.tool = tool;
    return p;
}

void check_incoming_input(const Provenance& p, const std::string& where) {
    if (p.kind == SlfKind::Outgoing || p.kind == SlfKind::Reference)
        throw Error(where, "an incoming SLF (Li; slf:kind incoming, or a file without provenance)",
                    fmt::format("an {} SLF{} (slf:kind {})", to_string(p.kind), p.btf.empty() ? "" : " of " + p.btf, to_string(p.kind)));
}

namespace exr {

void write_provenance(Imf::Header& header, const Provenance& p) {
    header.insert(kAttrKind, Imf::StringAttribute(to_string(p.kind)));
    auto str = [&](const char* name, const std::string& v) {
        if (!v.empty()) header.insert(name, Imf::StringAttribute(v));
    };
    str(kAttrScene, p.scene);
    str(kAttrSceneHash, p.scene_hash);
    str(kAttrMeshHash, p.mesh_hash);
    str(kAttrBtf, p.btf);
    str(kAttrSourceDirections, p.source_directions);
    str(kAttrTool, p.tool);
    if (p.uv_scale > 0) header.insert(kAttrUvScale, Imf::FloatAttribute(p.uv_scale));
}

Provenance read_provenance(const Imf::Header& header, const std::string& where) {
    Provenance p;
    auto str = [&](const char* name, std::string& out) {
        if (header.find(name) == header.end()) return;
        const auto* a = header.findTypedAttribute<Imf::StringAttribute>(name);
        if (!a) throw Error(where, fmt::format("attribute {} of type string", name), header[name].typeName());
        out = a->value();
    };
    std::string kind;
    str(kAttrKind, kind);
    if (!kind.empty()) p.kind = parse_slf_kind(kind, fmt::format("{}: attribute {}", where, kAttrKind));
    str(kAttrScene, p.scene);
    str(kAttrSceneHash, p.scene_hash);
    str(kAttrMeshHash, p.mesh_hash);
    str(kAttrBtf, p.btf);
    str(kAttrSourceDirections, p.source_directions);
    str(kAttrTool, p.tool);
    if (header.find(kAttrUvScale) != header.end()) {
        const auto* a = header.findTypedAttribute<Imf::FloatAttribute>(kAttrUvScale);
        if (!a || !(std::isfinite(a->value()) && a->value() > 0))
            throw Error(where, fmt::format("attribute {} a finite float > 0", kAttrUvScale),
                        a ? fmt::format("{}", a->value()) : std::string(header[kAttrUvScale].typeName()));
        p.uv_scale = a->value();
    }
    return p;
}

}  // namespace exr

}  // namespace slf
