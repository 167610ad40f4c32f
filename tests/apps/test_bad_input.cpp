// The bad-input catalogue: every command and every format, each bad input answered
// with exit status 2, exactly one stderr line "error: ..." that names the file or option and
// what was expected, and no output (nor a temporary of one) left behind.
//
// The fixtures -- good files made by the project's own commands, and bad ones derived from them
// by cutting, byte patches of header attributes (same length, so the file stays well formed) or
// hand-written text -- are made once for the whole table.
#include "slf/slf/exr_io.h"
#include "test_util.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace slf {
namespace {

namespace fs = std::filesystem;
using test::run_slf;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

void spit(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

// `bytes` with the `nth` occurrence (0-based) of `pattern` replaced by `with` (same length).
std::string patched(std::string bytes, const std::string& pattern, const std::string& with, int nth = 0) {
    EXPECT_EQ(pattern.size(), with.size());
    std::size_t at = bytes.find(pattern);
    for (int i = 0; i < nth && at != std::string::npos; ++i) at = bytes.find(pattern, at + 1);
    EXPECT_NE(at, std::string::npos) << "pattern not found: " << pattern;
    if (at != std::string::npos) bytes.replace(at, pattern.size(), with);
    return bytes;
}

// The 4-byte little-endian int `value` written over the value of EXR attribute `name` of type
// `type` (its nth occurrence): the value starts after "name\0type\0" and the 4-byte size.
std::string with_int_attribute(std::string bytes, const std::string& name, const std::string& type, std::int32_t value, int nth = 0,
                               std::size_t offset = 0) {
    const std::string key = name + std::string(1, '\0') + type + std::string(1, '\0');
    std::size_t at = bytes.find(key);
    for (int i = 0; i < nth && at != std::string::npos; ++i) at = bytes.find(key, at + 1);
    EXPECT_NE(at, std::string::npos) << name;
    if (at == std::string::npos) return bytes;
    std::memcpy(bytes.data() + at + key.size() + 4 + offset, &value, 4);
    return bytes;
}

// The declared size of attribute `name` (nth occurrence) replaced by `size`.
std::string with_attribute_size(std::string bytes, const std::string& name, const std::string& type, std::int32_t size) {
    const std::string key = name + std::string(1, '\0') + type + std::string(1, '\0');
    const std::size_t at = bytes.find(key);
    EXPECT_NE(at, std::string::npos) << name;
    if (at != std::string::npos) std::memcpy(bytes.data() + at + key.size(), &size, 4);
    return bytes;
}

// Every occurrence of a box2i dataWindow set to (0, 0)-(side - 1, side - 1).
std::string with_data_windows(std::string bytes, std::int32_t side) {
    const std::string key = std::string("dataWindow") + '\0' + "box2i" + '\0';
    for (std::size_t at = bytes.find(key); at != std::string::npos; at = bytes.find(key, at + 1)) {
        const std::int32_t box[4] = {0, 0, side - 1, side - 1};
        std::memcpy(bytes.data() + at + key.size() + 4, box, 16);
    }
    return bytes;
}

class BadInput : public ::testing::Test {
protected:
    static fs::path s_dir;

    static void SetUpTestSuite() {
        s_dir = fs::temp_directory_path() / ("slfkit-bad-input-" + std::to_string(::getpid()));
        fs::remove_all(s_dir);
        fs::create_directories(s_dir);
        const fs::path& d = s_dir;
        auto must = [&](const std::string& args) {
            auto r = run_slf(args, d);
            ASSERT_EQ(r.status, 0) << args << ": " << r.err;
        };
        // Good files, from the project's own commands.
        must("synth --size 16 --directions parabolic:2 -o " + q(d / "good.exr") + " --mesh-out " + q(d / "good.obj"));
        must("compress " + q(d / "good.exr") + " -o " + q(d / "good.slfc") +
             " --clusters 2 --components 1 --iterations 2 --no-checkpoint");
        must("btf make lambert:0.5 --size 2 --directions parabolic:2 -o " + q(d / "good.btf.exr"));
        must("export " + q(d / "good.exr") + " -o " + q(d / "views"));
        // Provenance: an outgoing SLF, and a mesh other than the one good.exr was made on.
        must("generate " + q(d / "good.exr") + " --btf " + q(d / "good.btf.exr") + " --basis naive --view-directions parabolic:2 -o " +
             q(d / "good-lo.exr"));
        must("synth --size 4 --directions parabolic:2 -o " + q(d / "other.exr") + " --mesh-resolution 2 --mesh-out " +
             q(d / "other.obj"));

        const std::string exr = slurp(d / "good.exr"), btf = slurp(d / "good.btf.exr"), slfc = slurp(d / "good.slfc");
        // EXR-based files cut, emptied, replaced by text.
        spit(d / "empty.exr", "");
        spit(d / "text.exr", "this is not an OpenEXR file\n");
        spit(d / "cut.exr", exr.substr(0, exr.size() / 2));
        spit(d / "header-only.exr", exr.substr(0, 200));
        spit(d / "cut.btf.exr", btf.substr(0, btf.size() / 2));
        spit(d / "cut.slfc", slfc.substr(0, slfc.size() / 2));
        spit(d / "empty.slfc", "");
        // Class 4: a header attribute declaring a size far beyond the file.
        spit(d / "bomb.exr", with_attribute_size(exr, "slf:directionSet", "string", 0x7fffff00));
        spit(d / "bomb.btf.exr", with_attribute_size(btf, "btf:name", "string", 0x7ffffff0));
        spit(d / "bomb-env.exr", with_attribute_size(slurp(d / "views" / "view_000.exr"), "channels", "chlist", 0x40000000));
        // Class 5: data windows far larger than the file can hold (8000^2 texels in ~5 KB).
        spit(d / "huge-window.exr", with_data_windows(exr, 8000));
        spit(d / "huge-window.btf.exr", with_data_windows(btf, 30000));
        // Class 7: headers that disagree with themselves or with the data.
        spit(d / "atlas-size.exr", with_int_attribute(exr, "slf:atlasSize", "v2i", 17));
        spit(d / "direction-index.exr", with_int_attribute(exr, "slf:directionIndex", "int", 3, 1));
        spit(d / "explicit99.exr", patched(exr, "parabolic:2", "explicit:99"));
        spit(d / "no-format-part.exr", patched(exr, "slf:format", "slf:formaX", 2));
        spit(d / "direction-count.exr", with_int_attribute(exr, "slf:directionCount", "int", 9));
        spit(d / "wrong-format.exr", patched(exr, "slf-raw", "slf-rax"));
        spit(d / "version9.exr", with_int_attribute(exr, "slf:version", "int", 9));
        spit(d / "explicit99.btf.exr", patched(btf, "parabolic:2", "explicit:99"));
        spit(d / "view-index.btf.exr", with_int_attribute(btf, "btf:viewIndex", "int", 7, 1));
        spit(d / "tile-size.btf.exr", with_int_attribute(btf, "btf:tileSize", "v2i", -4));
        spit(d / "version3.btf.exr", with_int_attribute(btf, "btf:version", "int", 3));
        spit(d / "clusters.slfc", with_int_attribute(slfc, "slfc:clusters", "int", 0));
        spit(d / "format.slfc", patched(slfc, "slf-compressed", "slf-compresseX"));
        spit(d / "kind.exr", patched(exr, "synthetic", "synthetiX"));
        spit(d / "kind.slfc", patched(slfc, "synthetic", "synthetiX"));

        // Meshes.
        spit(d / "index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 99/3\n");
        spit(d / "uv-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/7\n");
        spit(d / "inf.obj", "v 1e999 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
        spit(d / "inf-uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1e999 0\nvt 0 1\nf 1/1 2/2 3/3\n");
        spit(d / "no-uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        // tinyobjloader reads "nan" and "inf" as 0: refused by the loader's own scan.
        spit(d / "nan.obj", "# a NaN vertex\nv 0 0 0\nv 1 nan 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
        spit(d / "inf-normal.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 -inf 1\nf 1//1 2//2 3//1\n");
        const std::string buffer = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
        auto gltf = [&](const std::string& nodes, const std::string& accessor_view, const std::string& view_buffer) {
            return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": )" + nodes +
                   R"(, "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "buffers": [{"byteLength": 36, "uri": ")" +
                   buffer + R"("}], "bufferViews": [{"buffer": )" + view_buffer +
                   R"(, "byteLength": 36}], "accessors": [{"bufferView": )" + accessor_view +
                   R"(, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}]})";
        };
        spit(d / "good.gltf", gltf(R"([{"mesh": 0}])", "0", "0"));
        spit(d / "view-index.gltf", gltf(R"([{"mesh": 0}])", "5", "0"));
        spit(d / "buffer-index.gltf", gltf(R"([{"mesh": 0}])", "0", "3"));
        spit(d / "cycle.gltf", gltf(R"([{"mesh": 0, "children": [1]}, {"children": [0]}])", "0", "0"));
        spit(d / "child-index.gltf", gltf(R"([{"mesh": 0, "children": [9]}])", "0", "0"));
        spit(d / "text.glb", "glTF not really");

        // Scenes.
        const std::string object = R"("object": {"mesh": "good.obj"})";
        spit(d / "overflow.json",
             "{" + object + R"(, "lights": [{"corner": [0, 0, 1e999], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0], "radiance": 1}]})");
        spit(d / "unknown-key.json", "{" + object + R"(, "materail": {}})");
        spit(d / "missing-mesh.json", R"({"object": {"mesh": "no-such.obj"}})");
        spit(d / "nan-scene.json", R"({"object": {"mesh": "good.obj"}, "surfaces": [{"mesh": "nan.obj"}]})");
        spit(d / "nan-object.json", R"({"object": {"mesh": "nan.obj"}})");
        spit(d / "bad-index-scene.json", R"({"object": {"mesh": "index.obj"}})");
        spit(d / "cycle-scene.json", R"({"object": {"mesh": "good.obj"}, "surfaces": [{"mesh": "cycle.gltf"}]})");
        spit(d / "version2.json", "{" + object + R"(, "version": 2})");
        spit(d / "not-json.json", "{\"object\": ");
        spit(d / "huge-float.json", "{" + object + R"(, "environment": {"radiance": [1e39, 0, 0]}})");
        spit(d / "camera-size.json", "{" + object + R"(, "cameras": [{"name": "c", "width": -3}]})");
        spit(d / "env-missing.json", "{" + object + R"(, "environment": {"map": "no-sky.exr"}})");
        spit(d / "env-bomb.json", "{" + object + R"(, "environment": {"map": "bomb-env.exr"}})");
        {  // an environment map negative beyond rounding (-0.5 with a maximum of 1)
            RgbaImage env;
            env.width = 8, env.height = 4;
            env.rgba.assign(8 * 4 * 4, 1.0f);
            env.rgba[4 * 9] = -0.5f;
            write_rgba_exr(d / "negative-env.exr", env, ExrPixelType::Half);
        }
        spit(d / "env-negative.json", "{" + object + R"(, "environment": {"map": "negative-env.exr"}})");

        // View folders.
        auto views = [&](const std::string& name, const std::string& manifest) {
            fs::create_directories(d / name);
            for (int v = 0; v < 4; ++v) {
                const std::string f = "view_00" + std::to_string(v) + ".exr";
                fs::copy_file(d / "views" / f, d / name / f, fs::copy_options::overwrite_existing);
            }
            spit(d / name / "directions.json", manifest);
        };
        const std::string files = R"("files": ["view_000.exr", "view_001.exr", "view_002.exr", "view_003.exr"])";
        views("duplicates", R"({"directions": [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 1]], )" + files + "}");
        views("count-mismatch", R"({"directions": [[0, 0, 1]], )" + files + "}");
        views("non-unit", R"({"directions": [[0, 0, 2], [0, 0.6, 0.8], [0.6, 0, 0.8], [0, -0.6, 0.8]], )" + files + "}");
        views("not-json", "[1, 2");
        views("missing-file", R"({"directions": [[0, 0, 1]], "files": ["nope.exr"]})");
        fs::create_directories(d / "empty-folder");

        // UBO2003 folders.
        fs::create_directories(d / "ubo-missing");
        for (const char* f : {"tl000_pl000_tv000_pv000.exr", "tl000_pl000_tv030_pv090.exr", "tl030_pl090_tv000_pv000.exr"})
            fs::copy_file(d / "views" / "view_000.exr", d / "ubo-missing" / f);
        fs::create_directories(d / "ubo-none");
        spit(d / "ubo-none" / "readme.txt", "no images");

        // Scene packages.
        fs::create_directories(d / "bad.slfscene");
        spit(d / "bad.slfscene" / "scene.json",
             R"({"format": "slfscene", "version": 1, "objects": [{"name": "a", "mesh": "meshes/a.obj", "slfc": "objects/a.slfc"}]})");
        fs::create_directories(d / "format.slfscene");
        spit(d / "format.slfscene" / "scene.json", R"({"format": 7, "version": 1})");
    }

    static void TearDownTestSuite() {
        std::error_code ec;
        if (!::testing::Test::HasFailure()) fs::remove_all(s_dir, ec);
    }
};

fs::path BadInput::s_dir;

struct Case {
    std::string args;                   // with {D} for the fixture folder, {O} for the output
    std::vector<std::string> expected;  // each must appear in the error line
    std::string output = "out.exr";     // must not exist afterwards
};

std::string expand(std::string s, const fs::path& d, const fs::path& out) {
    for (std::size_t at; (at = s.find("{D}")) != std::string::npos;) s.replace(at, 3, d.string());
    for (std::size_t at; (at = s.find("{O}")) != std::string::npos;) s.replace(at, 3, out.string());
    return s;
}

TEST_F(BadInput, EveryCaseExitsTwoWithOneErrorLineAndNoOutput) {
    const std::vector<Case> cases = {
        // Raw SLF files through every command that reads one.
        {"info {D}/missing.exr", {"missing.exr", "expected an existing file"}},
        {"info {D}/empty.exr", {"empty.exr", "expected a readable OpenEXR file"}},
        {"info {D}/text.exr", {"text.exr", "magic number"}},
        {"info {D}/header-only.exr", {"header-only.exr", "expected a readable OpenEXR file"}},
        {"info {D}/views", {"views", "expected a file, found a directory"}},
        {"slices {D}/cut.exr -o {O}", {"cut.exr", "expected a readable OpenEXR file"}, "out.png"},
        {"export {D}/bomb.exr -o {O}", {"bomb.exr", "attribute 'slf:directionSet'", "past the end"}, "out-views"},
        {"resample {D}/huge-window.exr -o {O}", {"huge-window.exr", "chunk offset tables"}},
        {"compress {D}/huge-window.exr -o {O} --no-checkpoint", {"huge-window.exr"}, "out.slfc"},
        // Fits this input cannot support or this machine cannot hold, refused up front.
        {"compress {D}/good.exr -o {O} --map-side 64 --no-checkpoint", {"--map-side", "valid texels (224)", "9684 values"}, "out.slfc"},
        {"compress {D}/good.exr -o {O} --shard-rows 300 --no-checkpoint", {"--shard-rows", "a multiple of 256", "300"}, "out.slfc"},
        {"compress {D}/good.exr -o {O} --warm-start-growth 65 --no-checkpoint", {"--warm-start-growth", "65"}, "out.slfc"},
        {"compress {D}/good.exr -o {O} --candidates 33 --no-checkpoint", {"--candidates", "33"}, "out.slfc"},
        {"compress {D}/good.exr -o {O} --reduced-iterations -1 --no-checkpoint", {"--reduced-iterations", "-1"}, "out.slfc"},
        {"--max-memory 1M compress {D}/good.exr -o {O} --no-checkpoint",
         {"within the memory limit", "--max-memory", "--map-side 8"},
         "out.slfc"},
        {"--max-memory 100K generate {D}/good.exr --btf {D}/good.btf.exr -o {O}",
         {"within the memory limit", "--max-memory", "parabolic:8"}},
        {"info {D}/atlas-size.exr", {"atlas-size.exr", "slf:atlasSize equal to the data window (16 x 16)", "17 x 16"}},
        {"info {D}/direction-index.exr", {"direction-index.exr", "slf:directionIndex = 1 in part view_001", "found 3"}},
        {"info {D}/explicit99.exr", {"explicit99.exr", "explicit:4", "\"explicit:99\""}},
        {"info {D}/no-format-part.exr", {"no-format-part.exr", "slf:format = \"slf-raw\" in part view_001"}},
        {"info {D}/direction-count.exr", {"direction-count.exr", "10 parts (mask + 9 views)", "5 parts"}},
        {"resample {D}/wrong-format.exr -o {O}", {"wrong-format.exr", "a raw SLF", "slf-rax"}},
        {"info {D}/version9.exr", {"version9.exr", "slf:version between 1 and 1", "9"}},
        {"info {D}/good.btf.exr", {"good.btf.exr", "a raw SLF"}},
        {"generate {D}/cut.exr --btf {D}/good.btf.exr -o {O}", {"cut.exr", "expected a readable OpenEXR file"}},
        {"rd {D}/text.exr -o {O}", {"text.exr", "magic number"}, "out-rd"},
        {"--max-memory 4K info {D}/good.exr", {"good.exr", "within the memory limit", "--max-memory"}},
        {"--max-memory lots info {D}/good.exr", {"--max-memory", "a memory size such as 512M"}},
        {"--max-memory 0 info {D}/good.exr", {"--max-memory", "a memory size"}},
        // Outputs that name an input or cannot be written.
        {"resample {D}/good.exr -o {D}/good.exr", {"--output", "an output other than the input"}, "never-written"},
        {"compress {D}/good.exr -o {D}/good.exr --no-checkpoint", {"--output", "an output other than the input"}, "never-written"},
        {"decompress {D}/good.slfc -o {D}/good.slfc", {"--output", "an output other than the input"}, "never-written"},
        {"btf slices {D}/good.btf.exr -o {D}/good.btf.exr", {"--output", "an output other than the input FILE"}, "never-written"},
        {"synth --size 8 -o {D}/no-such-folder/x.exr", {"no-such-folder", "expected"}, "no-such-folder/x.exr"},
        // View folders (slf import, directions.json).
        {"import {D}/duplicates -o {O}", {"directions.json", "distinct directions", "directions 0 and 1"}},
        {"import {D}/count-mismatch -o {O}", {"directions.json", "one file per direction (1 directions)", "4 files"}},
        {"import {D}/non-unit -o {O}", {"directions.json", "unit direction 0"}},
        {"import {D}/not-json -o {O}", {"directions.json", "valid JSON"}},
        {"import {D}/missing-file -o {O}", {"nope.exr", "an image listed in"}},
        {"import {D}/empty-folder -o {O}", {"directions.json", "a directions manifest", "an empty folder"}},
        {"import {D}/no-such-folder -o {O}", {"no-such-folder", "a folder of per-view images"}},
        // Compressed SLFs.
        {"decompress {D}/cut.slfc -o {O}", {"cut.slfc", "expected a readable .slfc"}},
        {"decompress {D}/empty.slfc -o {O}", {"empty.slfc", "expected a readable OpenEXR file"}},
        {"decompress {D}/good.exr -o {O}", {"good.exr", "a compressed SLF"}},
        {"decompress {D}/clusters.slfc -o {O}", {"clusters.slfc", "slfc:clusters"}},
        {"decompress {D}/format.slfc -o {O}", {"format.slfc", "slf-compresseX"}},
        {"eval {D}/good.exr {D}/cut.slfc", {"cut.slfc", "expected a readable .slfc"}, "never-written"},
        {"render {D}/cut.slfc --mesh {D}/good.obj --cpu -o {O}", {"cut.slfc", "expected a readable .slfc"}, "out.png"},
        // BTFs.
        {"btf info {D}/cut.btf.exr", {"cut.btf.exr", "expected a readable OpenEXR"}, "never-written"},
        {"btf info {D}/bomb.btf.exr", {"bomb.btf.exr", "attribute 'btf:name'", "past the end"}, "never-written"},
        {"btf info {D}/huge-window.btf.exr", {"huge-window.btf.exr", "a readable OpenEXR file whose"}, "never-written"},
        {"btf info {D}/explicit99.btf.exr", {"explicit99.btf.exr", "btf:lightSet = 'explicit:4'", "'explicit:99'"}, "never-written"},
        {"btf info {D}/view-index.btf.exr", {"view-index.btf.exr", "btf:viewIndex = 1 in view part 2", "found 7"}, "never-written"},
        {"btf info {D}/tile-size.btf.exr", {"tile-size.btf.exr", "a positive tile size"}, "never-written"},
        {"btf info {D}/version3.btf.exr", {"version3.btf.exr", "BTF format version 1", "3"}, "never-written"},
        {"btf info {D}/good.exr", {"good.exr", "btf:format = 'slf-btf'"}, "never-written"},
        {"btf slices {D}/text.exr -o {O}", {"text.exr", "magic number"}, "out.png"},
        {"generate {D}/good.exr --btf {D}/explicit99.btf.exr -o {O}", {"explicit99.btf.exr", "explicit:4"}},
        {"swap {D}/good.exr --btf {D}/cut.btf.exr -o {O}", {"cut.btf.exr", "expected a readable OpenEXR"}, "out.slfc"},
        // Provenance (docs/file-formats.md): an outgoing SLF is no incoming one; a mesh is the SLF's own; kinds are known.
        {"generate {D}/good-lo.exr --btf {D}/good.btf.exr -o {O}", {"good-lo.exr", "expected an incoming SLF", "found an outgoing SLF"}},
        {"swap {D}/good-lo.exr --btf {D}/good.btf.exr --basis lights --no-cache -o {O}",
         {"good-lo.exr", "expected an incoming SLF"},
         "out.slfc"},
        {"render {D}/good.slfc --mesh {D}/other.obj --cpu -o {O}",
         {"--mesh", "slf:meshHash fnv1a64:", "other.obj' with hash fnv1a64:"},
         "out.png"},
        {"info {D}/kind.exr", {"kind.exr", "slf:kind", "an SLF kind", "\"synthetiX\""}, "never-written"},
        {"render {D}/kind.slfc --mesh {D}/good.obj --cpu -o {O}", {"kind.slfc", "slf:kind", "\"synthetiX\""}, "out.png"},
        {"btf make fabric --size 1024 --directions parabolic:64 -o {O}", {"PRESET", "within the memory limit", "GiB"}, "out.btf.exr"},
        {"btf make velvet -o {O}", {"PRESET", "a preset leather-light"}, "out.btf.exr"},
        {"btf make lambert:0.5 --directions spiral:3 -o {O}", {"--directions", "a direction set"}, "out.btf.exr"},
        {"btf import {D}/ubo-missing -o {O}", {"ubo-missing", "missing"}, "out.btf.exr"},
        {"btf import {D}/ubo-none -o {O}", {"ubo-none"}, "out.btf.exr"},
        {"btf import {D}/no-such-folder -o {O}", {"no-such-folder"}, "out.btf.exr"},
        // Meshes and scenes.
        {"render {D}/good.slfc --mesh {D}/index.obj --cpu -o {O}", {"index.obj", "99"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/uv-index.obj --cpu -o {O}", {"uv-index.obj"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/inf.obj --cpu -o {O}",
         {"inf.obj", "finite vertex positions", "'1e999' at vertex 1 (line 1)"},
         "out.png"},
        {"render {D}/good.slfc --mesh {D}/inf-uv.obj --cpu -o {O}", {"inf-uv.obj", "finite texture coordinates", "at vt 2"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/no-uv.obj --cpu -o {O}", {"no-uv.obj"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/view-index.gltf --cpu -o {O}", {"view-index.gltf", "bufferView index below 1", "5"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/buffer-index.gltf --cpu -o {O}", {"buffer-index.gltf", "buffer index below 1", "3"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/cycle.gltf --cpu -o {O}", {"cycle.gltf", "acyclic node hierarchy"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/child-index.gltf --cpu -o {O}", {"child-index.gltf", "node indices below 1", "9"}, "out.png"},
        {"render {D}/good.slfc --mesh {D}/text.glb --cpu -o {O}", {"text.glb", "a readable glTF 2.0 file"}, "out.png"},
        {"scene import {D}/view-index.gltf -o {O}", {"view-index.gltf"}, "out.json"},
        {"scene import {D}/cycle.gltf -o {O}", {"cycle.gltf", "cycle"}, "out.json"},
        {"scene import {D}/buffer-index.gltf -o {O}", {"buffer-index.gltf"}, "out.json"},
        {"scene info {D}/overflow.json", {"overflow.json", "valid JSON"}, "never-written"},
        {"scene info {D}/unknown-key.json", {"unknown-key.json", "materail"}, "never-written"},
        {"scene info {D}/missing-mesh.json", {"missing-mesh.json", "/object/mesh"}, "never-written"},
        {"scene info {D}/bad-index-scene.json", {"index.obj", "99"}, "never-written"},
        {"scene info {D}/cycle-scene.json", {"cycle.gltf", "acyclic node hierarchy"}, "never-written"},
        {"scene info {D}/version2.json", {"version2.json", "/version"}, "never-written"},
        {"scene info {D}/not-json.json", {"not-json.json", "valid JSON"}, "never-written"},
        {"scene info {D}/huge-float.json",
         {"huge-float.json", "/environment/radiance/0", "finite number within float range"},
         "never-written"},
        {"scene info {D}/camera-size.json", {"camera-size.json", "/cameras/0/width"}, "never-written"},
        {"scene info {D}/env-missing.json", {"env-missing.json", "/environment/map"}, "never-written"},
        {"scene export-mesh {D}/unknown-key.json -o {O}", {"unknown-key.json", "materail"}, "out.obj"},
        {"bake incoming {D}/overflow.json -o {O} --no-checkpoint", {"overflow.json", "valid JSON"}},
        {"bake incoming {D}/missing-mesh.json -o {O} --no-checkpoint", {"missing-mesh.json", "/object/mesh"}},
        {"bake incoming {D}/nan-scene.json -o {O} --no-checkpoint --size 16 --spp 1",
         {"nan.obj", "finite vertex positions", "'nan' at vertex 2 (line 3)"}},
        {"bake outgoing {D}/nan-object.json -o {O} --no-checkpoint --size 16 --spp 1", {"nan.obj", "'nan' at vertex 2"}},
        {"scene info {D}/nan-scene.json", {"nan.obj", "finite vertex positions"}, "never-written"},
        {"render {D}/good.slfc --mesh {D}/inf-normal.obj --cpu -o {O}",
         {"inf-normal.obj", "finite normals", "'-inf' at vn 2"},
         "out.png"},
        {"bake incoming {D}/env-negative.json --quick -o {O} --no-checkpoint",
         {"negative-env.exr", "negative only by rounding", "at pixel (1, 1)"}},
        {"bake incoming {D}/env-bomb.json -o {O} --no-checkpoint --size 16 --spp 1", {"bomb-env.exr", "attribute 'channels' (chlist)"}},
        {"precompute {D}/unknown-key.json -o {O}", {"unknown-key.json", "materail"}, "out.slfscene"},
        // Adaptive sampling where it does not apply.
        {"bake outgoing cushion-box --target-error 0.02 --independent-directions --size 16 -o {O} --no-checkpoint",
         {"--target-error", "shared view directions", "--independent-directions"},
         "out.exr"},
        {"bake outgoing cushion-box --target-error 0.02 --spp 8 --max-spp 4 --size 16 -o {O} --no-checkpoint",
         {"--max-spp", "at least --spp (8)", "found 4"},
         "out.exr"},
        {"precompute cushion-box --target-error 0.02 --max-spp 2 -o {O}",
         {"--max-spp", "at least the minimum", "found 2"},
         "out.slfscene"},
        // Light tracing: an unknown route, no photons.
        {"precompute cushion-box --indirect rays -o {O}", {"--indirect", "rays"}, "out.slfscene"},
        {"precompute cushion-box --photons 0 -o {O}", {"--photons", "0"}, "out.slfscene"},
        {"scene info no-such-scene", {"no-such-scene"}, "never-written"},
        // The generated interior: counts and tessellation within range, a glTF output.
        {"scene generate --objects 5 -o {O}", {"--objects", "not in range"}, "out.glb"},
        {"scene generate --detail nan -o {O}", {"--detail", "finite number", "'nan'"}, "out.glb"},
        {"scene generate -o {O}", {"out.obj", "ending in .gltf or .glb", ".obj"}, "out.obj"},
        // Scene packages.
        {"render {D}/bad.slfscene -o {O}", {"scene.json", "/objects/0", "an existing file"}, "out.png"},
        {"render {D}/format.slfscene -o {O}", {"scene.json", "\"format\": \"slfscene\""}, "out.png"},
        // glTF export: wrong file kind, missing mesh, unwritable or unsupported output.
        {"export-gltf {D}/good.exr --mesh {D}/good.obj -o {O}", {"good.exr"}, "out.glb"},
        {"export-gltf {D}/good.slfc -o {O}", {"--mesh", "needs --mesh"}, "out.glb"},
        {"export-gltf {D}/good.slfc --mesh {D}/no-uv.obj -o {O}", {"no-uv.obj", "atlas uvs"}, "out.gltf"},
        {"export-gltf {D}/good.slfc --mesh {D}/missing.obj -o {O}", {"missing.obj"}, "out.gltf"},
        {"export-gltf {D}/no-such.slfscene -o {O}", {"no-such.slfscene", "no such file"}, "out.glb"},
        {"export-gltf {D}/good.slfc --mesh {D}/good.obj -o {O}", {"--output", "a .glb or .gltf file"}, "out.fbx"},
        {"export-gltf {D}/good.slfc --mesh {D}/good.obj -o /proc/out.glb", {"--output", "writable folder"}, "never-written"},
        // Output formats follow the extension: refused before any work.
        {"render {D}/good.slfc --mesh {D}/good.obj --cpu -o {O}", {"-o", ".tif"}, "out.tif"},
        {"render {D}/good.slfc --mesh {D}/good.obj --cpu -o {O}", {"-o", "8-bit image"}, "out.exr"},
        {"render {D}/good.slfc --mesh {D}/good.obj --cpu -o {D}/never.png --hdr {O}", {"--hdr", "HDR image"}, "out.png"},
        {"slices {D}/good.exr -o {O}", {"--output", ".bmp"}, "out.bmp"},
        {"scene export-mesh cushion-box -o {O}", {"--output", ".obj, .gltf or .glb"}, "out.stl"},
    };
    ASSERT_GE(cases.size(), 60u);
    int index = 0;
    for (const Case& c : cases) {
        const fs::path out_dir = s_dir / ("case-" + std::to_string(index++));
        fs::create_directories(out_dir);
        const fs::path out = out_dir / c.output;
        const std::string args = expand(c.args, s_dir, out);
        auto r = run_slf(args, out_dir);
        EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
        EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << args << "\n" << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
        for (const std::string& e : c.expected)
            EXPECT_NE(r.err.find(expand(e, s_dir, out)), std::string::npos) << args << "\n  expected '" << e << "' in: " << r.err;
        EXPECT_FALSE(fs::exists(out)) << args;
        EXPECT_TRUE(test::temporaries(out_dir).empty()) << args;
    }
    // No input was touched: the good files still read.
    EXPECT_EQ(run_slf("info " + q(s_dir / "good.exr"), s_dir).status, 0);
    EXPECT_EQ(run_slf("btf info " + q(s_dir / "good.btf.exr"), s_dir).status, 0);
}

}  // namespace
}  // namespace slf
