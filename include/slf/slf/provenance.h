// Provenance of an SLF file: what kind of field it holds and what it was made from (normative:
// docs/file-formats.md, "Provenance"). Raw SLFs carry it in part 0 ("mask"), .slfc files in part
// 0 ("bases"), as the string attributes slf:kind, slf:scene, slf:sceneHash, slf:meshHash,
// slf:btf, slf:sourceDirectionSet, slf:tool and the float slf:uvScale. Every field is optional:
// files written before provenance existed read as kind "unknown" with empty fields.
#pragma once

#include "slf/core/math.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace slf {

// incoming: Li(x, wi) of the object (bake incoming); outgoing: Lo(x, wo) generated from an
// incoming SLF and a BTF (generate, swap); reference: Lo path traced with the BTF in the scene
// (bake outgoing); synthetic: an analytic test field (synth); imported: a folder of per-view
// images (import) whose origin slfkit cannot tell.
enum class SlfKind { Unknown, Incoming, Outgoing, Reference, Synthetic, Imported };
std::string to_string(SlfKind kind);
// "unknown", "incoming", ...; throws slf::Error(where, ...) on another name.
SlfKind parse_slf_kind(const std::string& name, const std::string& where);

struct Provenance {
    SlfKind kind = SlfKind::Unknown;
    std::string scene;              // the scene's name (built-in) or file it was baked from
    std::string scene_hash;         // "fnv1a64:<16 hex>" of Scene::digest(); empty: unknown
    std::string mesh_hash;          // mesh_hash() of the object's mesh; empty: unknown
    std::string btf;                // the BTF file (outgoing, reference); empty: none or unknown
    float uv_scale = 0;             // BTF tile repetitions across the atlas; 0: none or unknown
    std::string source_directions;  // direction set of the field it was derived from (Li's for Lo)
    std::string tool;               // the command that wrote it, e.g. "slf bake incoming"

    bool operator==(const Provenance&) const = default;
};

// A 64-bit digest of a mesh's atlas geometry, independent of vertex numbering and triangle order:
// the sum (mod 2^64) over triangles of FNV-1a of its three corners' positions and uvs (float bits,
// -0 as +0, corners in winding order), mixed with the triangle count. Normals and tangents are
// left out (loaders recompute them). A mesh written as OBJ (shortest round-trip decimals) or
// glTF and read back hashes the same. Formatted "fnv1a64:<16 hex digits>".
std::string mesh_hash(const std::vector<Vec3f>& positions, const std::vector<Vec2f>& uvs,
                      const std::vector<std::array<std::uint32_t, 3>>& triangles);
std::string format_digest(std::uint64_t digest);  // "fnv1a64:<16 hex digits>"

// The provenance of an outgoing SLF generated from `incoming` (its scene and mesh kept) with the
// BTF file `btf` at `uv_scale`; source_directions = the incoming SLF's direction set.
Provenance outgoing_provenance(const Provenance& incoming, const std::string& incoming_directions, const std::string& btf, float uv_scale,
                               const std::string& tool);

// Throws slf::Error(where, ...) unless the field may be the input of generate/swap: an incoming
// SLF, or one of unknown, synthetic or imported kind (slfkit cannot tell); outgoing and
// reference SLFs are refused.
void check_incoming_input(const Provenance& p, const std::string& where);

// One line per known field, "kind: incoming, scene: cushion-box (fnv1a64:...), ..."; "unknown"
// when nothing is known.
std::string describe(const Provenance& p);

}  // namespace slf
