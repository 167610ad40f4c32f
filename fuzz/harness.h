// What each fuzz target feeds to which reader, shared by the libFuzzer targets (fuzz_*.cpp) and
// the regression test (tests/fuzz/test_fuzz_regressions.cpp), which replays tests/data/fuzz/.
//
// feed_<target>(data, size, run) prepares the input (a file, a folder) and passes each reader
// call to run(call): the fuzz targets' run swallows slf::Error only; the test's checks that
// the call ends in slf::Error or success, nothing else.
#pragma once

#include "fuzz_util.h"

#include "slf/bake/checkpoint.h"
#include "slf/compress/local_pca.h"
#include "slf/compress/slfc_io.h"
#include "slf/dist/shared_read.h"
#include "slf/generate/projection_cache.h"
#include "slf/material/btf_io.h"
#include "slf/material/ubo_import.h"
#include "slf/package/importer.h"
#include "slf/package_format/manifest.h"
#include "slf/scene/mesh.h"
#include "slf/scene/scene.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/view_folder.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace slf::fuzz {

namespace fs = std::filesystem;

// --- EXR-based formats ------------------------------------------------------------------------

template <class Run>
void feed_slf_exr(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "input.exr");
    run([&] { read_slf_exr_info(path); });
    run([&] { read_slf_exr(path); });
    // A share of the rows, as a rank of `mpirun slf compress` reads it (read_slf_exr_shared):
    // from row 0 to 6 (by the input's size), 33 rows, so that a share starts and ends inside a band.
    run([&] {
        SlfReadOptions rows;
        rows.first_row = static_cast<int>(size % 7);
        rows.last_row = rows.first_row + 33;
        read_slf_exr(path, rows);
    });
    // A band, as a rank of `mpirun slf compress` holds it (read_slf_exr_band): the mask only,
    // then rows from row 1 to 5 (by the input's size), 21 rows.
    run([&] { read_slf_exr_band(path, 0, 0); });
    run([&] {
        const int first = 1 + static_cast<int>(size % 5);
        read_slf_exr_band(path, first, first + 21);
    });
}

template <class Run>
void feed_slfc(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "input.slfc");
    run([&] { read_slfc(path); });
}

template <class Run>
void feed_btf_exr(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "input.btf.exr");
    run([&] { read_btf_info(path); });
    run([&] { read_btf_exr(path); });
}

// Plain RGBA EXR images: environment maps, the per-view images of `slf import` and the EXR
// images of UBO2003 folders all go through read_rgba_exr.
template <class Run>
void feed_env_map(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "sky.exr");
    run([&] { read_rgba_exr(path); });
}

// --- Projection caches: a source file with a fixed size and time, as the seeds' stamp --------

inline const BasisSpec& cache_basis() {
    static const BasisSpec basis = BasisSpec::spherical_harmonics(3);
    return basis;
}
inline const fs::path& cache_source() {
    static const fs::path path = [] {
        fs::path p = scratch_dir() / "source.exr";
        write_bytes(p, "0123456789abcdef", 16);
        fs::last_write_time(p, fs::file_time_type(std::chrono::seconds(1700000000)));
        return p;
    }();
    return path;
}
inline const DirectionSet& cache_incoming() {
    static const DirectionSet set = DirectionSet::parse("hemicube", "fuzz");
    return set;
}
inline const DirectionSet& cache_views() {
    static const DirectionSet set = DirectionSet::parse("parabolic:2", "fuzz");
    return set;
}

template <class Run>
void feed_projection_cache(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "input.proj");
    run([&] { read_projection_cache(path, cache_source(), cache_basis()); });
    run([&] { read_btf_projection_cache(path, cache_source(), cache_basis(), cache_incoming(), cache_views()); });
}

inline void write_projection_cache_seeds(const fs::path& dir) {
    fs::create_directories(dir);
    ProjectedIncoming li;
    li.basis = cache_basis();
    li.width = 3, li.height = 2;
    li.directions = cache_incoming();
    li.mask = {1, 1, 0, 1, 0, 1};
    li.dense_size = 9;
    li.dense.assign(li.texel_count() * 3 * li.dense_size, 0.5f);
    write_projection_cache(dir / "li.proj", li, cache_source());
    ProjectedBtf btf;
    btf.basis = cache_basis();
    btf.width = 2, btf.height = 1;
    btf.incoming = cache_incoming();
    btf.views = cache_views();
    btf.dense_size = 9;
    btf.transfer.assign(btf.texel_count() * 3 * btf.views.size() * btf.dense_size, 0.25f);
    write_btf_projection_cache(dir / "btf.proj", btf, cache_source());
}

// --- Bake checkpoints: one fixed job, 20 x 12 items in 8 x 8 tiles, 3 floats per item ---------

inline constexpr int kCheckpointWidth = 20, kCheckpointHeight = 12, kCheckpointTile = 8;
inline constexpr std::size_t kCheckpointFloats = 3;
inline constexpr std::uint64_t kCheckpointIdentity = 0x5eed5eed5eedull;

inline const std::vector<std::vector<std::uint32_t>>& checkpoint_tile_items() {
    static const auto items = [] {
        const int tx = (kCheckpointWidth + kCheckpointTile - 1) / kCheckpointTile;
        const int ty = (kCheckpointHeight + kCheckpointTile - 1) / kCheckpointTile;
        std::vector<std::vector<std::uint32_t>> out(static_cast<std::size_t>(tx * ty));
        for (int t = 0; t < tx * ty; ++t) {
            const int x0 = (t % tx) * kCheckpointTile, y0 = (t / tx) * kCheckpointTile;
            for (int y = y0; y < std::min(y0 + kCheckpointTile, kCheckpointHeight); ++y)
                for (int x = x0; x < std::min(x0 + kCheckpointTile, kCheckpointWidth); ++x)
                    if ((x + y) % 5 != 0)
                        out[static_cast<std::size_t>(t)].push_back(static_cast<std::uint32_t>(y * kCheckpointWidth + x));
        }
        return out;
    }();
    return items;
}

inline std::size_t resume_checkpoint(const fs::path& path, std::uint64_t identity) {
    const auto& items = checkpoint_tile_items();
    std::vector<float> values(static_cast<std::size_t>(kCheckpointWidth) * kCheckpointHeight * kCheckpointFloats, 0.0f);
    std::vector<std::uint8_t> done(items.size(), 0);
    Checkpoint ckpt(path, identity, kCheckpointWidth, kCheckpointHeight, kCheckpointTile, kCheckpointFloats);
    return ckpt.resume(values, done, items);
}

template <class Run>
void feed_checkpoint(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "input.ckpt");
    run([&] { resume_checkpoint(path, kCheckpointIdentity); });
}

// --- the compression fit's checkpoints (docs/file-formats.md, "Compression checkpoints") ------
// A fixed small fit with a reduced subsample stage (600 rows of 12 values near a 4-dimensional
// subspace, 3 clusters x 1 component, 128-row subsample, 256-row shards), resumed from the input
// as its checkpoint. Mutations would almost never get past the checkpoint's FNV-1a checksum (its
// last 8 bytes) or its identity (bytes 8-15, a digest of the data and options), so an input of at
// least 24 bytes gets this fit's identity and a recomputed checksum: the parser and the resume
// see everything else as the input has it.
struct FitFixture {
    std::vector<float> values;
    FitData data;
    FitOptions options;
    std::uint64_t identity = 0;
};

inline std::uint64_t fnv1a64(const char* p, std::size_t n) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(p[i])) * 1099511628211ull;
    return h;
}

inline std::string read_all(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

// The fixture, made by a fit whose checkpoint `seeds` (if given) receives as it stood after
// every iteration, and finished.
inline FitFixture make_fit_fixture(const fs::path* seeds) {
    FitFixture f;
    const std::size_t n = 600, d = 12;
    std::uint64_t z = 7;
    auto next = [&] {
        z = z * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<float>((z >> 40) & 0xffffff) / 16777216.0f - 0.5f;
    };
    f.values.resize(n * d);
    for (std::size_t r = 0; r < n; ++r) {
        const float a[4] = {next(), next(), next(), 1.0f + 0.2f * next()};
        for (std::size_t j = 0; j < d; ++j) f.values[r * d + j] = a[j % 4] * (1.0f + 0.1f * static_cast<float>(j / 4)) + 1e-3f * next();
    }
    f.data.data = f.values.data();
    f.data.stride = d;
    for (std::uint32_t j = 0; j < d; ++j) f.data.columns.push_back(j);
    for (std::uint32_t r = 0; r < n; ++r) f.data.rows.push_back(r);
    f.options.clusters = 3;
    f.options.components = 1;
    f.options.max_iterations = 4;
    f.options.warm_start_rows = 128;
    f.options.warm_start_max_iterations = 3;
    f.options.warm_start_residual = 1e-2;  // the 4-dimensional span: a reduced stage
    // Then the reduced stage on all rows among 2 candidate clusters, and the last stage's
    // one reassignment among the carried candidates: every stage kind a checkpoint can hold
    // (its stage model included), as `slf compress`'s default schedule has them.
    f.options.reduced_max_iterations = 3;
    f.options.candidates = 2;
    f.options.final_max_iterations = -1;
    f.options.shard_rows = 256;
    f.options.checkpoint = scratch_dir() / "fixture.ckpt";
    std::error_code ec;
    fs::remove(f.options.checkpoint, ec);  // a fixture made before in this process left it finished
    std::size_t iteration = 0;
    fit_local_pca(f.data, f.options, [&](const IterationReport&) {
        if (seeds)
            fs::copy_file(f.options.checkpoint, *seeds / fmt::format("iteration-{:02d}.ckpt", ++iteration),
                          fs::copy_options::overwrite_existing);
    });
    const std::string bytes = read_all(f.options.checkpoint);  // the finished fit's (kept)
    if (bytes.size() >= 16) std::memcpy(&f.identity, bytes.data() + 8, 8);
    if (seeds) fs::copy_file(f.options.checkpoint, *seeds / "finished.ckpt", fs::copy_options::overwrite_existing);
    f.options.checkpoint = scratch_dir() / "input.ckpt";
    return f;
}

inline const FitFixture& fit_fixture() {
    static const FitFixture fixture = make_fit_fixture(nullptr);
    return fixture;
}

template <class Run>
void feed_fit_checkpoint(const std::uint8_t* data, std::size_t size, Run&& run) {
    const FitFixture& f = fit_fixture();
    std::string bytes(reinterpret_cast<const char*>(data), size);
    if (bytes.size() >= 24) {
        std::memcpy(bytes.data() + 8, &f.identity, 8);
        const std::uint64_t sum = fnv1a64(bytes.data(), bytes.size() - 8);
        std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
    }
    write_bytes(f.options.checkpoint, bytes.data(), bytes.size());
    run([&] { fit_local_pca(f.data, f.options); });
}

inline void write_fit_checkpoint_seeds(const fs::path& dir) {
    fs::create_directories(dir);
    make_fit_fixture(&dir);
}

inline void write_checkpoint_seeds(const fs::path& dir) {
    fs::create_directories(dir);
    const auto& items = checkpoint_tile_items();
    auto write = [&](const fs::path& path, std::uint64_t identity, std::size_t tiles) {
        std::error_code ec;
        fs::remove(path, ec);
        Checkpoint ckpt(path, identity, kCheckpointWidth, kCheckpointHeight, kCheckpointTile, kCheckpointFloats);
        std::vector<float> values(static_cast<std::size_t>(kCheckpointWidth) * kCheckpointHeight * kCheckpointFloats, 0.0f);
        std::vector<std::uint8_t> done(items.size(), 0);
        ckpt.resume(values, done, items);
        for (std::size_t t = 0; t < tiles; ++t)
            ckpt.append(static_cast<std::uint32_t>(t), std::vector<float>(items[t].size() * kCheckpointFloats, 0.125f * float(t + 1)));
    };
    write(dir / "complete.ckpt", kCheckpointIdentity, items.size());
    write(dir / "partial.ckpt", kCheckpointIdentity, items.size() / 2);
    write(dir / "other-settings.ckpt", kCheckpointIdentity + 1, 1);
    const fs::path torn = dir / "torn.ckpt";
    fs::copy_file(dir / "complete.ckpt", torn, fs::copy_options::overwrite_existing);
    fs::resize_file(torn, fs::file_size(torn) - 7);
}

// --- Scenes, meshes -----------------------------------------------------------------------------

// Relative paths of scene JSON resolve against a folder holding a small mesh (quad.obj) and an
// environment map (sky.exr), so inputs that name them get past the file checks.
inline const fs::path& scene_dir() {
    static const fs::path dir = [] {
        fs::path d = scratch_dir() / "scene";
        fs::create_directories(d);
        const std::string quad =
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
            "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
        write_bytes(d / "quad.obj", quad.data(), quad.size());
        RgbaImage sky;
        sky.width = 4, sky.height = 2;
        sky.rgba.assign(4 * 2 * 4, 1.0f);
        write_rgba_exr(d / "sky.exr", sky, ExrPixelType::Half);
        return d;
    }();
    return dir;
}

template <class Run>
void feed_scene_json(const std::uint8_t* data, std::size_t size, Run&& run) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    run([&] { parse_scene(text, "scene.json", scene_dir()); });
}

template <class Run>
void feed_obj(const std::uint8_t* data, std::size_t size, Run&& run) {
    const auto path = write_input(data, size, "input.obj");
    run([&] { load_mesh(path); });
}

// .gltf text or .glb binary (by the first bytes), through the mesh loader and the importer.
template <class Run>
void feed_gltf(const std::uint8_t* data, std::size_t size, Run&& run) {
    const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    const auto path = write_input(data, size, binary ? "input.glb" : "input.gltf");
    run([&] { load_mesh(path); });
    run([&] { read_gltf(path); });
}

// --- View folders, UBO2003 folders, scene packages ---------------------------------------------

// Four small views view_000.exr .. view_003.exr beside the fuzzed directions.json.
inline const fs::path& views_dir() {
    static const fs::path dir = [] {
        fs::path d = scratch_dir() / "views";
        fs::create_directories(d);
        RgbaImage img;
        img.width = 4, img.height = 4;
        img.has_alpha = true;
        img.rgba.assign(4 * 4 * 4, 0.5f);
        for (int v = 0; v < 4; ++v) write_rgba_exr(d / fmt::format("view_{:03d}.exr", v), img, ExrPixelType::Half);
        return d;
    }();
    return dir;
}

template <class Run>
void feed_directions_json(const std::uint8_t* data, std::size_t size, Run&& run) {
    write_bytes(views_dir() / "directions.json", data, size);
    run([&] { import_view_folder(views_dir()); });
}

// Every input line a file name; each named file a copy of one small EXR image.
template <class Run>
void feed_ubo_names(const std::uint8_t* data, std::size_t size, Run&& run) {
    static const fs::path image = [] {
        fs::path p = scratch_dir() / "ubo-image.exr";
        RgbaImage img;
        img.width = 2, img.height = 2;
        img.rgba.assign(2 * 2 * 4, 0.25f);
        write_rgba_exr(p, img, ExrPixelType::Half);
        return p;
    }();
    constexpr std::size_t kMaxNames = 256;
    const fs::path dir = scratch_dir() / "ubo";
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
    std::string name;
    std::size_t count = 0;
    while (count < kMaxNames && std::getline(lines, name)) {
        // Names a file system cannot hold are no reader's input.
        if (name.empty() || name.size() > 200 || name == "." || name == ".." ||
            name.find_first_of(std::string("/\0", 2)) != std::string::npos)
            continue;
        fs::copy_file(image, dir / name, fs::copy_options::overwrite_existing, ec);
        if (!ec) ++count;
    }
    run([&] { import_ubo_folder(dir); });
}

// A package folder holding the files the seeds name (meshes/a.obj, objects/a.slfc, ...).
inline const fs::path& package_dir() {
    static const fs::path dir = [] {
        fs::path d = scratch_dir() / "room.slfscene";
        for (const char* sub : {"meshes", "objects", "cache"}) fs::create_directories(d / sub);
        for (const char* f : {"meshes/a.obj", "meshes/surface-b.obj", "objects/a.slfc", "cache/a.li.exr", "sky.exr"})
            write_bytes(d / f, "x", 1);
        return d;
    }();
    return dir;
}

template <class Run>
void feed_slfscene(const std::uint8_t* data, std::size_t size, Run&& run) {
    write_bytes(package_dir() / kManifestName, data, size);
    run([&] { read_package(package_dir()); });
}

inline void write_slfscene_seeds(const fs::path& dir) {
    fs::create_directories(dir);
    PackageManifest m;
    m.folder = package_dir();
    m.source = "fuzz";
    m.quality = "preview";
    PackageObject a;
    a.name = "a";
    a.mesh = package_dir() / "meshes/a.obj";
    a.slfc = package_dir() / "objects/a.slfc";
    a.incoming = package_dir() / "cache/a.li.exr";
    a.btf = package_dir() / "sky.exr";
    a.uv_scale = 2;
    a.atlas_size = 16;
    a.slfc_bytes = 1;
    m.objects.push_back(a);
    m.surfaces.push_back({"b", package_dir() / "meshes/surface-b.obj", Vec3f(1, 1, 1)});
    m.lights.push_back({});
    m.lights.back().name = "ceiling";
    m.cameras.push_back({});
    m.cameras.back().name = "overview";
    m.environment_map = package_dir() / "sky.exr";
    write_manifest(m);
    fs::copy_file(package_dir() / kManifestName, dir / "manifest.json", fs::copy_options::overwrite_existing);
    m.environment_map.clear();
    m.environment = Vec3f(0.5f, 0.5f, 0.5f);
    m.objects[0].btf.clear();
    m.objects[0].incoming.clear();
    write_manifest(m);
    fs::copy_file(package_dir() / kManifestName, dir / "manifest-plain.json", fs::copy_options::overwrite_existing);
}

}  // namespace slf::fuzz
