// Writing to a full disk: bake, compress and precompute write into a small tmpfs that a filler
// file has left almost no room on. Each must fail with one error line that names a file on that
// disk and exit 2 (docs/conventions.md, "Failures"), leave no output and no temporary under the
// final name, and succeed -- resuming from its checkpoint or partial package where it left one
// -- with the same command once there is room, with the bits of a run that never failed.
// Mounting a tmpfs needs root (CI runs as root); elsewhere the tests skip and say why.
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <sys/mount.h>
#include <sys/statvfs.h>

namespace slf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kDiskSize = "8m";     // the tmpfs: room for each job's whole output
constexpr std::uintmax_t kRoomLeft = 8192;  // bytes the filler leaves: less than any output here

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

std::string file_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class FullDisk : public ::testing::Test {
protected:
    void SetUp() override {
        m_dir = test::scratch_dir();
        m_disk = m_dir / "disk";
        fs::create_directories(m_disk);
        const std::string options = std::string("size=") + kDiskSize;
        if (::mount("tmpfs", m_disk.c_str(), "tmpfs", 0, options.c_str()) != 0)
            GTEST_SKIP() << "cannot mount a tmpfs at " << m_disk << " (needs root): " << std::strerror(errno);
        m_mounted = true;
    }
    void TearDown() override {
        if (m_mounted) ::umount2(m_disk.c_str(), MNT_DETACH);
    }

    // Fills the disk but kRoomLeft bytes.
    void fill() {
        struct statvfs s {};
        ASSERT_EQ(::statvfs(m_disk.c_str(), &s), 0);
        const std::uintmax_t free_bytes = static_cast<std::uintmax_t>(s.f_bavail) * s.f_frsize;
        ASSERT_GT(free_bytes, kRoomLeft);
        std::ofstream(m_disk / "filler", std::ios::binary) << std::string(free_bytes - kRoomLeft, 'x');
    }
    void make_room() { fs::remove(m_disk / "filler"); }

    // The failed run: exit 2, one error line naming a file on the disk, no `output`, no
    // temporary left anywhere on the disk.
    void expect_clean_failure(const test::RunResult& r, const fs::path& output) {
        EXPECT_EQ(r.status, 2) << r.err;
        EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find(m_disk.string()), std::string::npos) << "the message names no file on the full disk: " << r.err;
        EXPECT_FALSE(fs::exists(output)) << output;
        EXPECT_TRUE(test::temporaries(m_disk).empty());
    }

    // `slf ARGS -o ref` (the run that never fails), then `-o out` on the full disk (a clean
    // failure), then `-o out` again once there is room (it succeeds).
    void fail_then_resume(const std::string& args, const fs::path& ref, const fs::path& out) {
        ASSERT_EQ(test::run_slf(args + " -o " + quoted(ref), m_dir).status, 0);
        ASSERT_NO_FATAL_FAILURE(fill());
        expect_clean_failure(test::run_slf(args + " -o " + quoted(out), m_dir), out);
        make_room();
        const test::RunResult again = test::run_slf(args + " -o " + quoted(out), m_dir);
        ASSERT_EQ(again.status, 0) << again.err;
    }

    fs::path m_dir, m_disk;
    bool m_mounted = false;
};

TEST_F(FullDisk, BakeFailsCleanlyAndResumes) {
    const fs::path ref = m_dir / "ref.exr", out = m_disk / "li.exr";
    ASSERT_NO_FATAL_FAILURE(fail_then_resume("bake incoming cushion-box --quick --size 24 --spp 2 --tile 8", ref, out));
    EXPECT_EQ(file_bytes(out), file_bytes(ref));
    EXPECT_FALSE(fs::exists(m_disk / "li.exr.ckpt")) << "the checkpoint outlived the finished bake";
}

TEST_F(FullDisk, CompressFailsCleanlyAndResumes) {
    const fs::path input = m_dir / "synth.exr";
    ASSERT_EQ(test::run_slf("synth --size 48 --directions parabolic:8 -o " + quoted(input), m_dir).status, 0);
    const fs::path ref = m_dir / "ref.slfc", out = m_disk / "synth.slfc";
    ASSERT_NO_FATAL_FAILURE(fail_then_resume("compress " + quoted(input) + " --clusters 8 --components 2", ref, out));
    EXPECT_EQ(file_bytes(out), file_bytes(ref));
}

TEST_F(FullDisk, PrecomputeFailsCleanlyAndResumes) {
    const fs::path ref = m_dir / "ref.slfscene", out = m_disk / "room.slfscene";
    ASSERT_NO_FATAL_FAILURE(fail_then_resume("precompute cushion-room --texel-density 4 --spp 1 --clusters 2", ref, out));
    // Every .slfc of the package has the bits of the run that never failed.
    std::size_t compared = 0;
    for (const auto& e : fs::directory_iterator(ref / "objects")) {
        if (e.path().extension() != ".slfc") continue;
        EXPECT_EQ(file_bytes(out / "objects" / e.path().filename()), file_bytes(e.path())) << e.path().filename();
        ++compared;
    }
    EXPECT_GT(compared, 0u);
}

}  // namespace
}  // namespace slf
