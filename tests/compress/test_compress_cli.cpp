#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/slf/exr_io.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

extern char** environ;

namespace slf {
namespace {

namespace fs = std::filesystem;

std::string file_bytes_of(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

void write_file(const fs::path& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary);
    f << bytes;
}

TEST(CompressCli, CompressEvalDecompressRd) {
    const fs::path dir = test::scratch_dir();
    const std::string in = (dir / "s.exr").string(), out = (dir / "s.slfc").string();
    ASSERT_EQ(test::run_slf("synth --size 32 -o " + in, dir).status, 0);
    auto r = test::run_slf(fmt::format("compress {} -o {} --clusters 8 --components 3 --bits 8 --threads 2 --json", in, out), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["clusters"], 8);
    EXPECT_EQ(j["weight_encoding"], "unorm8");
    EXPECT_FALSE(j["iterations"].empty());
    r = test::run_slf(fmt::format("eval {} {} --json --heatmap {}", in, out, (dir / "heat").string()), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    j = nlohmann::json::parse(r.out);
    EXPECT_GT(j["relative_rms"].get<double>(), 0);
    EXPECT_LT(j["relative_rms"].get<double>(), 0.2);
    EXPECT_GT(j["ratio_raw_half"].get<double>(), 1);
    EXPECT_GT(j["zip_half_bytes"].get<double>(), 0);
    EXPECT_TRUE(fs::exists(dir / "heat" / "error_all.png"));
    r = test::run_slf(fmt::format("eval {} {}", in, out), dir);
    EXPECT_NE(r.out.find("PSNR"), std::string::npos) << r.out;
    const std::string back = (dir / "back.exr").string();
    ASSERT_EQ(test::run_slf(fmt::format("decompress {} -o {}", out, back), dir).status, 0);
    SlfFileInfo info = read_slf_exr_info(back);
    EXPECT_EQ(info.width, 32);
    EXPECT_EQ(info.directions.name(), "parabolic:8");
    ASSERT_EQ(test::run_slf(fmt::format("decompress {} -o {} --level 2", out, (dir / "l2.exr").string()), dir).status, 0);
    EXPECT_EQ(read_slf_exr_info(dir / "l2.exr").width, 8);
    r = test::run_slf(fmt::format("rd {} -o {} --clusters 2,4 --components 1,2 --pca-components 1,2,4 --vq-clusters 4,16 "
                                  "--iterations 3",
                                  in, (dir / "rd").string()),
                      dir);
    ASSERT_EQ(r.status, 0) << r.err;
    for (const char* f : {"rd.md", "rd.json", "rd.png"}) EXPECT_TRUE(fs::exists(dir / "rd" / f)) << f;
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(CompressCli, BadInputsExitWithStatus2) {
    const fs::path dir = test::scratch_dir();
    const std::string in = (dir / "s.exr").string();
    ASSERT_EQ(test::run_slf("synth --size 16 -o " + in, dir).status, 0);
    auto expect_2 = [&](const std::string& args, const std::string& fragment) {
        auto r = test::run_slf(args, dir);
        EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
        EXPECT_NE(r.err.find(fragment), std::string::npos) << args << "\n" << r.err;
        EXPECT_EQ(r.err.find("internal"), std::string::npos) << r.err;
    };
    const std::string out = (dir / "o.slfc").string();
    expect_2(fmt::format("compress {} -o {} --clusters 60000 --components 2", in, out), "valid texels");
    expect_2(fmt::format("compress {} -o {} --clusters 4 --components 157", in, out), "components");
    expect_2(fmt::format("compress {} -o {} --method pca --clusters 4", in, out), "--method pca");
    expect_2(fmt::format("compress {} -o {} --method fancy", in, out), "local-pca, pca or vq");
    EXPECT_FALSE(fs::exists(out));
    // NaN input (FLOAT EXR can hold it).
    SurfaceLightField nan_slf(8, 8, DirectionSet::parabolic(8));
    nan_slf.texel(3)[7] = std::numeric_limits<float>::quiet_NaN();
    SlfWriteOptions wo;
    wo.pixel_type = ExrPixelType::Float;
    write_slf_exr(dir / "nan.exr", nan_slf, wo);
    expect_2(fmt::format("compress {} -o {} --clusters 2 --components 1", (dir / "nan.exr").string(), out), "NaN");
    // Corrupt and truncated .slfc.
    {
        std::ofstream f(dir / "bad.slfc", std::ios::binary);
        f << std::string(1000, 'z');
    }
    expect_2(fmt::format("eval {} {}", in, (dir / "bad.slfc").string()), "bad.slfc");
    expect_2(fmt::format("decompress {} -o {}", (dir / "bad.slfc").string(), (dir / "x.exr").string()), "bad.slfc");
    ASSERT_EQ(test::run_slf(fmt::format("compress {} -o {} --clusters 2 --components 1", in, out), dir).status, 0);
    std::string bytes;
    {
        std::ifstream f(out, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(f), {});
    }
    {
        std::ofstream f(dir / "trunc.slfc", std::ios::binary);
        f << bytes.substr(0, bytes.size() / 2);
    }
    expect_2(fmt::format("decompress {} -o {}", (dir / "trunc.slfc").string(), (dir / "x.exr").string()), "trunc.slfc");
    expect_2(fmt::format("decompress {} -o {} --level 40", out, (dir / "x.exr").string()), "--level");
    EXPECT_FALSE(fs::exists(dir / "x.exr"));
}

// --weights bc4 / bc5 and --zstd: the same fit, the block file's codes, zstd files read like
// plain ones; `slf info` reports file and GPU bytes. Then bad input: a truncated or corrupt zstd
// frame, trailing bytes, a block file whose blocks part is cut short -- one error line, status 2,
// no output file.
TEST(CompressCli, BlockWeightsZstdFilesAndTheirBadInputs) {
    const fs::path dir = test::scratch_dir();
    const std::string in = (dir / "s.exr").string();
    ASSERT_EQ(test::run_slf("synth --size 32 -o " + in, dir).status, 0);
    const std::string common = "--clusters 6 --components 3 --iterations 4 --no-checkpoint";
    const std::string bc4 = (dir / "bc4.slfc").string(), bc4z = (dir / "bc4z.slfc").string(), half = (dir / "half.slfc").string();
    ASSERT_EQ(test::run_slf(fmt::format("compress {} -o {} {} --weights bc4", in, bc4, common), dir).status, 0);
    auto r = test::run_slf(fmt::format("compress {} -o {} {} --weights bc4 --zstd 9 --json", in, bc4z, common), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["weight_encoding"], "bc4");
    ASSERT_EQ(test::run_slf(fmt::format("compress {} -o {} {}", in, half, common), dir).status, 0);
    EXPECT_TRUE(slfc_is_zstd(bc4z));
    EXPECT_FALSE(slfc_is_zstd(bc4));
    const CompressedSlf a = read_slfc(bc4), b = read_slfc(bc4z), h = read_slfc(half);
    EXPECT_EQ(a.encoding, WeightEncoding::Bc4);
    EXPECT_EQ(a.levels[0].blocks, b.levels[0].blocks);
    EXPECT_EQ(a.levels.back().weights, b.levels.back().weights);
    EXPECT_EQ(a.levels[0].cluster, h.levels[0].cluster);  // the same fit
    EXPECT_LT(a.payload_bytes(), h.payload_bytes());
    r = test::run_slf(fmt::format("info {} --json", bc4z), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["file_encoding"], "zstd");
    EXPECT_EQ(j["gpu_bytes"].get<std::uint64_t>(), a.payload_bytes());
    EXPECT_EQ(j["file_bytes"].get<std::uint64_t>(), fs::file_size(bc4z));
    r = test::run_slf(fmt::format("info {}", bc4), dir);
    EXPECT_NE(r.out.find("on the GPU"), std::string::npos) << r.out;
    // Conflicting options.
    r = test::run_slf(fmt::format("compress {} -o {} {} --weights bc4 --bits 8", in, (dir / "x.slfc").string(), common), dir);
    EXPECT_EQ(r.status, 2) << r.err;

    auto expect_2 = [&](const fs::path& file, const std::string& fragment) {
        const fs::path out = dir / "out.exr";
        auto res = test::run_slf(fmt::format("decompress {} -o {}", file.string(), out.string()), dir);
        EXPECT_EQ(res.status, 2) << file << "\n" << res.err;
        EXPECT_NE(res.err.find(fragment), std::string::npos) << file << "\n" << res.err;
        EXPECT_NE(res.err.find(file.filename().string()), std::string::npos) << res.err;
        EXPECT_EQ(res.err.find("internal"), std::string::npos) << res.err;
        EXPECT_EQ(std::count(res.err.begin(), res.err.end(), '\n'), 1) << res.err;
        EXPECT_FALSE(fs::exists(out));
    };
    const std::string zbytes = file_bytes_of(bc4z);
    write_file(dir / "ztrunc.slfc", zbytes.substr(0, zbytes.size() / 2));
    expect_2(dir / "ztrunc.slfc", "zstd");
    std::string flipped = zbytes;
    for (std::size_t i = zbytes.size() / 2; i < zbytes.size() / 2 + 32; ++i) flipped[i] = static_cast<char>(~flipped[i]);
    write_file(dir / "zflip.slfc", flipped);
    expect_2(dir / "zflip.slfc", "zstd");
    write_file(dir / "ztrail.slfc", zbytes + "xyz");
    expect_2(dir / "ztrail.slfc", "after the frame");
    write_file(dir / "zmagic.slfc", zbytes.substr(0, 6));
    expect_2(dir / "zmagic.slfc", "zstd");
    // A block file whose last blocks part declares fewer blocks than its level needs.
    CompressedSlf cut = a;
    cut.levels[0].blocks.resize(cut.levels[0].blocks.size() - 8);
    EXPECT_THROW(write_slfc(dir / "cut.slfc", cut), Error);
    const std::string pbytes = file_bytes_of(bc4);
    write_file(dir / "btrunc.slfc", pbytes.substr(0, pbytes.size() - 40));
    expect_2(dir / "btrunc.slfc", "btrunc.slfc");
}

// Reports in a fit checkpoint (u32 at byte 36, docs/file-formats.md), 0 while there is none.
std::uint32_t checkpoint_reports(const fs::path& ckpt) {
    std::ifstream f(ckpt, std::ios::binary);
    char head[40];
    if (!f.read(head, sizeof head)) return 0;
    std::uint32_t n = 0;
    std::memcpy(&n, head + 36, 4);
    return n;
}

std::string file_bytes(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// slf compress killed (SIGKILL) twice at different iterations resumes from its checkpoint each
// time, to a .slfc byte-identical to an uninterrupted run's; no output under the final name
// before, no checkpoint or temporary file after.
// --cluster-block 4 --bases half: a version-3 file, `slf info` reports the blocks and the GPU
// bytes; bad values: one error line, status 2, no output file (a file whose blocks mix clusters:
// BlockClusters.BadBlocksAndOptionsAreRefused).
TEST(CompressCli, ClusterBlocksAndTheirBadInputs) {
    const fs::path dir = test::scratch_dir();
    const std::string in = (dir / "s.exr").string();
    ASSERT_EQ(test::run_slf("synth --size 32 -o " + in, dir).status, 0);
    const std::string common = "--clusters 6 --components 3 --iterations 4 --no-checkpoint --weights bc4";
    const std::string blk = (dir / "blk.slfc").string();
    auto r = test::run_slf(fmt::format("compress {} -o {} {} --cluster-block 4 --block-refits 3 --bases half", in, blk, common), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const CompressedSlf c = read_slfc(blk);
    EXPECT_EQ(c.cluster_block, 4);
    EXPECT_TRUE(c.half_bases);
    r = test::run_slf(fmt::format("info {} --json", blk), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["cluster_block"], 4);
    EXPECT_EQ(j["bases"], "half");
    EXPECT_EQ(j["gpu_bytes"].get<std::uint64_t>(), c.payload_bytes());
    for (const char* bad : {"--cluster-block 3", "--bases double", "--block-refits -1"}) {
        r = test::run_slf(fmt::format("compress {} -o {} {} {}", in, (dir / "x.slfc").string(), common, bad), dir);
        EXPECT_EQ(r.status, 2) << bad << "\n" << r.err;
        EXPECT_NE(r.err.find("error"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(dir / "x.slfc")) << bad;
    }
}

TEST(CompressCli, KilledCompressResumesToTheSameFile) {
    const fs::path dir = test::scratch_dir();
    const std::string in = (dir / "s.exr").string();
    ASSERT_EQ(test::run_slf("synth --size 160 -o " + in, dir).status, 0);
    const std::string opts = " --clusters 32 --components 4 --tolerance 0 --iterations 30 --threads 1";
    const fs::path out = dir / "killed.slfc", ckpt = dir / "killed.slfc.ckpt";
    std::uint32_t last = 0;
    for (std::uint32_t kill_after : {3u, 8u}) {
        std::vector<std::string> args = {SLF_BINARY,     "--quiet", "compress",    in,  "-o",           out.string(), "--clusters", "32",
                                         "--components", "4",       "--tolerance", "0", "--iterations", "30",         "--threads",  "1"};
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        pid_t pid = 0;
        ASSERT_EQ(posix_spawn(&pid, SLF_BINARY, nullptr, nullptr, argv.data(), environ), 0);
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
        while (std::chrono::steady_clock::now() < deadline && checkpoint_reports(ckpt) < kill_after)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        ASSERT_EQ(::kill(pid, SIGKILL), 0);
        int status = 0;
        ASSERT_EQ(::waitpid(pid, &status, 0), pid);
        ASSERT_TRUE(WIFSIGNALED(status)) << "compress finished before it could be killed";
        EXPECT_FALSE(fs::exists(out)) << "a killed compress left its output";
        ASSERT_TRUE(fs::exists(ckpt));
        const std::uint32_t reports = checkpoint_reports(ckpt);
        EXPECT_GE(reports, kill_after);
        EXPECT_GE(reports, last);  // the second run went on from the first run's checkpoint
        last = reports;
    }
    auto r = test::run_slf(fmt::format("compress {} -o {}{} --json", in, out.string(), opts), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_GE(j["resumed_iterations"].get<std::uint32_t>(), last);
    EXPECT_FALSE(fs::exists(ckpt)) << "the checkpoint outlived a finished compress";

    const fs::path fresh = dir / "fresh.slfc";
    r = test::run_slf(fmt::format("compress {} -o {}{} --no-checkpoint --json", in, fresh.string(), opts), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["resumed_iterations"].get<int>(), 0);
    EXPECT_FALSE(fs::exists(dir / "fresh.slfc.ckpt"));
    const std::string a = file_bytes(out), b = file_bytes(fresh);
    EXPECT_FALSE(a.empty());
    EXPECT_TRUE(a == b) << "the resumed .slfc differs from an uninterrupted run's";
    EXPECT_TRUE(test::temporaries(dir).empty());

    // A damaged checkpoint is reported and ignored: same file again.
    { std::ofstream(ckpt, std::ios::binary) << std::string(5000, 'x'); }
    const fs::path again = dir / "again.slfc";
    r = test::run_slf(fmt::format("compress {} -o {}{} --checkpoint {}", in, again.string(), opts, ckpt.string()), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(file_bytes(again) == b);
    EXPECT_FALSE(fs::exists(ckpt));
}

}  // namespace
}  // namespace slf
