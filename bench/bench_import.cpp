// Scene import benchmark (slf scene import, target: a 1 M-triangle glTF imported in <= 10 s on
// 2 cores): the time to merely parse a generated .glb with tinygltf beside the whole import
// (read + flatten + materials, lightmap atlases, one OBJ per object + scene JSON). Median of
// kRepeats, 2 threads. Two scenes of ~1 M triangles each:
//   "lightmapped": one bumpy 10 x 10 m terrain whose TEXCOORD_1 is a usable lightmap (the
//                  importer checks it and keeps it);
//   "unwrapped":   100 bumpy pebbles of ~10 k triangles under a node hierarchy, no uvs at all
//                  (the importer generates every atlas);
//   "unwrapped_single": the terrain without uvs -- one atlas generated for 1 M triangles, the
//                  atlas generator's worst case (one run only: it takes over a minute).
// The load average (/proc/loadavg) is recorded before and after: the machine is shared.
#include "bench_util.h"

#include "slf/core/parallel.h"
#include "slf/package/importer.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <fstream>

using namespace slf;
using nlohmann::json;

namespace {

constexpr int kRepeats = 3;
constexpr int kThreads = 2;
constexpr double kTargetSeconds = 10;
constexpr float kTexelDensity = 32;  // the importer's default

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string line;
    std::getline(in, line);
    return line;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// A .glb being assembled: one binary chunk, float / uint32 accessors.
struct Glb {
    json root = {{"asset", {{"version", "2.0"}}},
                 {"scene", 0},
                 {"scenes", json::array({{{"nodes", json::array()}}})},
                 {"nodes", json::array()},
                 {"meshes", json::array()},
                 {"accessors", json::array()},
                 {"bufferViews", json::array()}};
    std::string bin;

    template <class T>
    int accessor(const std::vector<T>& v, int comps, int component_type, const char* type) {
        while (bin.size() % 4) bin += '\0';
        root["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", v.size() * sizeof(T)}});
        bin.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
        json a = {{"bufferView", root["bufferViews"].size() - 1},
                  {"componentType", component_type},
                  {"count", v.size() / std::size_t(comps)},
                  {"type", type}};
        if (comps == 3) {
            json lo = json::array(), hi = json::array();
            for (int c = 0; c < 3; ++c) {
                float l = 1e30f, h = -1e30f;
                for (std::size_t i = std::size_t(c); i < v.size(); i += 3) l = std::min(l, float(v[i])), h = std::max(h, float(v[i]));
                lo.push_back(l), hi.push_back(h);
            }
            a["min"] = lo, a["max"] = hi;
        }
        root["accessors"].push_back(a);
        return int(root["accessors"].size()) - 1;
    }
    int mesh(const std::string& name, const std::vector<float>& pos, const std::vector<std::uint32_t>& idx,
             const std::vector<float>& uv1) {
        json prim = {{"attributes", {{"POSITION", accessor(pos, 3, 5126, "VEC3")}}}, {"indices", accessor(idx, 1, 5125, "SCALAR")}};
        if (!uv1.empty()) prim["attributes"]["TEXCOORD_1"] = accessor(uv1, 2, 5126, "VEC2");
        root["meshes"].push_back({{"name", name}, {"primitives", json::array({prim})}});
        return int(root["meshes"].size()) - 1;
    }
    void write(const std::filesystem::path& path) const {
        json r = root;
        r["buffers"] = json::array({{{"byteLength", bin.size()}}});
        std::string text = r.dump();
        while (text.size() % 4) text += ' ';
        std::string data = bin;
        while (data.size() % 4) data += '\0';
        auto u32 = [](std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
        const auto total = std::uint32_t(12 + 8 + text.size() + 8 + data.size());
        std::ofstream(path, std::ios::binary) << "glTF" << u32(2) << u32(total) << u32(std::uint32_t(text.size())) << "JSON" << text
                                              << u32(std::uint32_t(data.size())) << "BIN" << '\0' << data;
    }
};

// A bumpy height field over [0, size]^2 (glTF x-z plane, +y up), n x n quads; uv1 the
// planar parameterisation with a margin.
void terrain(int n, float size, std::vector<float>& pos, std::vector<std::uint32_t>& idx, std::vector<float>& uv) {
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
            const float s = float(i) / float(n), t = float(j) / float(n);
            pos.insert(pos.end(), {s * size, 0.05f * std::sin(40 * s) * std::sin(37 * t), t * size});
            uv.insert(uv.end(), {0.01f + 0.98f * s, 0.01f + 0.98f * t});
        }
    const auto at = [&](int i, int j) { return std::uint32_t(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            idx.insert(idx.end(), {at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i + 1, j)});
}

// A bumpy sphere of radius ~0.2 m: 2 (rings - 1) segments triangles, poles shared.
void pebble(int rings, int segments, int seed, std::vector<float>& pos, std::vector<std::uint32_t>& idx) {
    const float r0 = 0.2f;
    auto add = [&](float x, float y, float z) { pos.push_back(x), pos.push_back(y), pos.push_back(z); };
    add(0, r0, 0);
    for (int i = 1; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const float th = kPi * float(i) / float(rings), ph = 2 * kPi * float(j) / float(segments);
            const float r = r0 * (1 + 0.08f * std::sin(5 * th + float(seed)) * std::sin(4 * ph));
            add(r * std::sin(th) * std::cos(ph), r * std::cos(th), -r * std::sin(th) * std::sin(ph));
        }
    add(0, -r0, 0);
    const auto ring = [&](int i, int j) { return std::uint32_t(1 + (i - 1) * segments + (j % segments)); };
    const auto south = std::uint32_t(pos.size() / 3 - 1);
    for (int j = 0; j < segments; ++j) idx.insert(idx.end(), {0, ring(1, j), ring(1, j + 1)});
    for (int i = 1; i + 1 < rings; ++i)
        for (int j = 0; j < segments; ++j)
            idx.insert(idx.end(), {ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    for (int j = 0; j < segments; ++j) idx.insert(idx.end(), {south, ring(rings - 1, j + 1), ring(rings - 1, j)});
}

std::size_t write_terrain(const std::filesystem::path& path, bool lightmap_uvs) {
    Glb g;
    std::vector<float> pos, uv;
    std::vector<std::uint32_t> idx;
    terrain(707, 10, pos, idx, uv);  // 999 698 triangles
    if (!lightmap_uvs) uv.clear();
    g.root["nodes"].push_back({{"name", "terrain"}, {"mesh", g.mesh("terrain", pos, idx, uv)}});
    g.root["scenes"][0]["nodes"].push_back(0);
    g.write(path);
    return idx.size() / 3;
}

std::size_t write_unwrapped(const std::filesystem::path& path) {
    Glb g;
    std::size_t triangles = 0;
    g.root["nodes"].push_back({{"name", "pebbles"}, {"children", json::array()}});
    g.root["scenes"][0]["nodes"].push_back(0);
    for (int k = 0; k < 100; ++k) {
        std::vector<float> pos;
        std::vector<std::uint32_t> idx;
        pebble(72, 70, k, pos, idx);  // 9 940 triangles
        triangles += idx.size() / 3;
        const std::string name = "pebble" + std::to_string(k);
        g.root["nodes"].push_back(
            {{"name", name}, {"mesh", g.mesh(name, pos, idx, {})}, {"translation", {0.5 * (k % 10), 0.2, 0.5 * (k / 10)}}});
        g.root["nodes"][0]["children"].push_back(g.root["nodes"].size() - 1);
    }
    g.write(path);
    return triangles;
}

json run_case(const std::string& name, const std::filesystem::path& glb, std::size_t triangles, const std::filesystem::path& work,
              int repeats = kRepeats) {
    std::vector<double> parse, total, read, lightmaps, write;
    ImportReport report;
    for (int r = 0; r < repeats; ++r) {
        parse.push_back(bench::time_seconds([&] {
            tinygltf::Model model;
            tinygltf::TinyGLTF loader;
            std::string err, warn;
            if (!loader.LoadBinaryFromFile(&model, &err, &warn, glb.string())) throw std::runtime_error(err);
        }));
        ImportOptions o;
        o.texel_density = kTexelDensity;
        total.push_back(bench::time_seconds([&] { report = import_scene(glb, work / (name + ".json"), o); }));
        read.push_back(report.seconds_read), lightmaps.push_back(report.seconds_lightmaps), write.push_back(report.seconds_write);
    }
    std::map<std::string, int> sources;
    for (const auto& ob : report.objects) ++sources[ob.uv_source];
    return {{"name", name},
            {"repeats", repeats},
            {"triangles", triangles},
            {"objects", report.objects.size()},
            {"glb_bytes", std::filesystem::file_size(glb)},
            {"uv_sources", sources},
            {"largest_atlas", std::max_element(report.objects.begin(), report.objects.end(),
                                               [](const auto& a, const auto& b) { return a.atlas_size < b.atlas_size; })
                                  ->atlas_size},
            {"parse_tinygltf_seconds_median", median(parse)},
            {"import_seconds_median", median(total)},
            {"import_read_seconds_median", median(read)},
            {"import_lightmaps_seconds_median", median(lightmaps)},
            {"import_write_seconds_median", median(write)},
            {"parse_seconds", parse},
            {"import_seconds", total},
            {"meets_target", median(total) <= kTargetSeconds}};
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    ThreadLimit limit(kThreads);
    const std::string load_before = load_average();
    json cases = json::array();
    const auto a = args.work / "lightmapped.glb", b = args.work / "unwrapped.glb", c = args.work / "unwrapped_single.glb";
    const std::size_t ta = write_terrain(a, true), tb = write_unwrapped(b), tc = write_terrain(c, false);
    cases.push_back(run_case("lightmapped", a, ta, args.work));
    cases.push_back(run_case("unwrapped", b, tb, args.work));
    cases.push_back(run_case("unwrapped_single", c, tc, args.work, 1));
    bench::write_json(args, {{"machine", bench::machine_json()},
                             {"threads", kThreads},
                             {"repeats", kRepeats},
                             {"texel_density", kTexelDensity},
                             {"target_seconds", kTargetSeconds},
                             {"cases", cases},
                             {"peak_rss_bytes", bench::peak_rss_bytes()},
                             {"load_average_before", load_before},
                             {"load_average_after", load_average()}});
    return 0;
}
