// Provenance of SLF files (docs/file-formats.md, "Provenance"): the attributes round-trip through
// a raw SLF, files without them read as "unknown", and the mesh hash ignores vertex numbering and
// triangle order but not geometry.
#include "slf/core/error.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/provenance.h"
#include "slf/slf/synth.h"
#include "test_util.h"

#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

Provenance sample_provenance() {
    Provenance p;
    p.kind = SlfKind::Outgoing;
    p.scene = "cushion-box";
    p.scene_hash = format_digest(0x0123456789abcdefull);
    p.mesh_hash = format_digest(42);
    p.btf = "/data/fabric.btf.exr";
    p.uv_scale = 2.5f;
    p.source_directions = "hemicube:8";
    p.tool = "slf generate";
    return p;
}

TEST(Provenance, RoundTripsThroughRawSlf) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf(4, 3, DirectionSet::parabolic(2));
    slf.set_provenance(sample_provenance());
    write_slf_exr(dir / "p.exr", slf);
    EXPECT_EQ(read_slf_exr_info(dir / "p.exr").provenance, sample_provenance());
    const SurfaceLightField back = read_slf_exr(dir / "p.exr");
    EXPECT_EQ(back.provenance(), sample_provenance());
    // Resampling keeps what the field is.
    EXPECT_EQ(back.resampled(DirectionSet::parabolic(3)).provenance(), sample_provenance());
}

TEST(Provenance, FilesWithoutItReadAsUnknown) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf(4, 3, DirectionSet::parabolic(2));
    slf.set_provenance(sample_provenance());
    write_slf_exr(dir / "p.exr", slf);
    // An older file: the attribute names renamed (same length), so OpenEXR keeps them as
    // attributes slfkit does not know.
    std::string bytes = slurp(dir / "p.exr");
    for (const char* name :
         {"slf:kind", "slf:scene", "slf:sceneHash", "slf:meshHash", "slf:btf", "slf:uvScale", "slf:sourceDirectionSet", "slf:tool"}) {
        const std::string key = std::string(name) + '\0';
        const std::size_t at = bytes.find(key);
        ASSERT_NE(at, std::string::npos) << name;
        bytes[at + 3] = 'X';  // "slfXkind"
    }
    std::ofstream(dir / "old.exr", std::ios::binary) << bytes;
    const Provenance p = read_slf_exr(dir / "old.exr").provenance();
    EXPECT_EQ(p, Provenance{});
    EXPECT_EQ(to_string(p.kind), "unknown");
    EXPECT_EQ(describe(p), "unknown");
}

TEST(Provenance, UnknownKindIsRefused) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf(2, 2, DirectionSet::parabolic(2));
    slf.provenance().kind = SlfKind::Incoming;
    write_slf_exr(dir / "p.exr", slf);
    std::string bytes = slurp(dir / "p.exr");
    const std::size_t at = bytes.find("incoming");
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, 8, "upcoming");
    std::ofstream(dir / "bad.exr", std::ios::binary) << bytes;
    const std::string e = test::error_of([&] { read_slf_exr_info(dir / "bad.exr"); });
    EXPECT_NE(e.find("slf:kind"), std::string::npos) << e;
    EXPECT_NE(e.find("\"upcoming\""), std::string::npos) << e;
}

TEST(Provenance, GenerateAndSwapRefuseOutgoingInputs) {
    Provenance p;
    for (SlfKind ok : {SlfKind::Unknown, SlfKind::Incoming, SlfKind::Synthetic, SlfKind::Imported}) {
        p.kind = ok;
        EXPECT_NO_THROW(check_incoming_input(p, "li.exr")) << to_string(ok);
    }
    for (SlfKind bad : {SlfKind::Outgoing, SlfKind::Reference}) {
        p.kind = bad;
        const std::string e = test::error_of([&] { check_incoming_input(p, "lo.exr"); });
        EXPECT_NE(e.find("lo.exr: expected an incoming SLF"), std::string::npos) << e;
        EXPECT_NE(e.find(to_string(bad)), std::string::npos) << e;
    }
    const Provenance lo = outgoing_provenance(sample_provenance(), "hemicube:4", "m.btf.exr", 3, "slf swap");
    EXPECT_EQ(lo.kind, SlfKind::Outgoing);
    EXPECT_EQ(lo.scene_hash, sample_provenance().scene_hash);
    EXPECT_EQ(lo.mesh_hash, sample_provenance().mesh_hash);
    EXPECT_EQ(lo.btf, "m.btf.exr");
    EXPECT_EQ(lo.uv_scale, 3.0f);
    EXPECT_EQ(lo.source_directions, "hemicube:4");
}

TEST(Provenance, MeshHashIgnoresNumberingButNotGeometry) {
    const TriangleMesh m = SynthObject().make_mesh(3);
    const std::string h = mesh_hash(m.positions, m.uvs, m.triangles);
    EXPECT_EQ(h.rfind("fnv1a64:", 0), 0u);
    EXPECT_EQ(h.size(), 8u + 16u);
    // Vertices renumbered (reversed) and triangles reordered (reversed): the same hash.
    const std::size_t n = m.positions.size();
    std::vector<Vec3f> pos(n);
    std::vector<Vec2f> uv(n);
    for (std::size_t i = 0; i < n; ++i) pos[n - 1 - i] = m.positions[i], uv[n - 1 - i] = m.uvs[i];
    std::vector<std::array<std::uint32_t, 3>> tris;
    for (auto it = m.triangles.rbegin(); it != m.triangles.rend(); ++it)
        tris.push_back({static_cast<std::uint32_t>(n - 1 - (*it)[0]), static_cast<std::uint32_t>(n - 1 - (*it)[1]),
                        static_cast<std::uint32_t>(n - 1 - (*it)[2])});
    EXPECT_EQ(mesh_hash(pos, uv, tris), h);
    // -0 hashes as +0.
    std::vector<Vec3f> signed_zero = m.positions;
    for (auto& p : signed_zero)
        for (int k = 0; k < 3; ++k)
            if (p[k] == 0.0f) p[k] = -0.0f;
    EXPECT_EQ(mesh_hash(signed_zero, m.uvs, m.triangles), h);
    // One uv moved by one float step, one position moved, one triangle fewer: other hashes.
    std::vector<Vec2f> moved_uv = m.uvs;
    moved_uv[5].x() = std::nextafter(moved_uv[5].x(), 2.0f);
    EXPECT_NE(mesh_hash(m.positions, moved_uv, m.triangles), h);
    std::vector<Vec3f> moved = m.positions;
    moved[7].z() += 1e-3f;
    EXPECT_NE(mesh_hash(moved, m.uvs, m.triangles), h);
    std::vector<std::array<std::uint32_t, 3>> fewer(m.triangles.begin(), m.triangles.end() - 1);
    EXPECT_NE(mesh_hash(m.positions, m.uvs, fewer), h);
    // Another resolution of the same object is another mesh.
    const TriangleMesh m4 = SynthObject().make_mesh(4);
    EXPECT_NE(mesh_hash(m4.positions, m4.uvs, m4.triangles), h);
}

}  // namespace
}  // namespace slf
