#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/core/large_buffer.h"
#include "slf/core/parallel.h"
#include "test_util.h"

#include <atomic>
#include <fstream>

#include <sys/wait.h>
#include <unistd.h>

namespace slf {
namespace {

TEST(Error, CarriesWhereExpectedFound) {
    Error e("scene.json", "an object", "an array");
    EXPECT_EQ(std::string(e.what()), "scene.json: expected an object, found an array");
    EXPECT_EQ(e.where(), "scene.json");
}

TEST(CheckDeathTest, AbortsWithFileAndLine) {
    EXPECT_DEATH(SLF_CHECK(1 + 1 == 3, "arithmetic {}", 42), "test_core.cpp:[0-9]+: check failed: 1 \\+ 1 == 3: arithmetic 42");
}

TEST(AtomicFile, CommitRenamesAndAbandonRemoves) {
    auto dir = test::scratch_dir();
    {
        AtomicFile f(dir / "sub" / "a.txt");
        std::ofstream(f.temp_path()) << "hello";
        EXPECT_FALSE(std::filesystem::exists(dir / "sub" / "a.txt"));
        f.commit();
    }
    EXPECT_TRUE(std::filesystem::exists(dir / "sub" / "a.txt"));
    {
        AtomicFile f(dir / "b.txt");
        std::ofstream(f.temp_path()) << "half";
    }  // not committed
    EXPECT_FALSE(std::filesystem::exists(dir / "b.txt"));
    EXPECT_TRUE(test::temporaries(dir).empty());
    write_file_atomic(dir / "c.txt", "abc");
    std::ifstream in(dir / "c.txt");
    std::string s;
    in >> s;
    EXPECT_EQ(s, "abc");
}

// Temporaries of processes that died during their final write (kill -9) are
// removed by the next write of the same output; a live process's are kept.
TEST(AtomicFile, StaleTemporariesOfDeadProcessesAreCleaned) {
    const auto dir = test::scratch_dir();
    // A pid that is not running: a child that has exited and been reaped.
    const pid_t dead = ::fork();
    if (dead == 0) ::_exit(0);
    ::waitpid(dead, nullptr, 0);
    const auto stale = dir / fmt::format(".out.tmp{}-0.exr", dead);
    const auto live = dir / fmt::format(".out.tmp{}-7.exr", ::getppid());  // our parent is alive
    const auto other = dir / fmt::format(".other.tmp{}-0.exr", dead);
    for (const auto& p : {stale, live, other}) std::ofstream(p) << "x";
    write_file_atomic(dir / "out.exr", "new");
    EXPECT_FALSE(std::filesystem::exists(stale));
    EXPECT_TRUE(std::filesystem::exists(live));
    EXPECT_TRUE(std::filesystem::exists(other));  // another output's: left to its own next write
    EXPECT_TRUE(std::filesystem::exists(dir / "out.exr"));
}

TEST(AtomicFile, UnwritableParentIsAnError) {
    auto dir = test::scratch_dir();
    std::ofstream(dir / "file") << "x";
    EXPECT_THROW(write_file_atomic(dir / "file" / "inside.txt", "x"), Error);
}

TEST(Parallel, CoversEveryIndexOnceWhateverTheThreadCount) {
    for (int threads : {1, 2}) {
        ThreadLimit limit(threads);
        std::vector<std::atomic<int>> hits(10007);
        parallel_for(hits.size(), 64, [&](size_t b, size_t e) {
            for (size_t i = b; i < e; ++i) hits[i]++;
        });
        for (auto& h : hits) ASSERT_EQ(h.load(), 1);
    }
}

TEST(Image, SrgbEncodingMatchesTheStandard) {
    EXPECT_EQ(encode_srgb8(0.0f), 0);
    EXPECT_EQ(encode_srgb8(1.0f), 255);
    EXPECT_EQ(encode_srgb8(2.0f), 255);
    EXPECT_EQ(encode_srgb8(0.18f), 118);  // 0.4613 * 255
    EXPECT_EQ(encode_srgb8(0.002f), 7);   // linear segment: 12.92 * 0.002 * 255 = 6.6
}

TEST(Image, TextIsDrawnInsideItsBox) {
    Image8 img(200, 30);
    img.draw_text(5, 5, "theta 30", Rgb8{255, 255, 255});
    int lit = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            if (img.at(x, y).r) {
                ++lit;
                EXPECT_GE(x, 5);
                EXPECT_LT(x, 5 + Image8::text_width("theta 30") + 1);
                EXPECT_LT(y, 5 + Image8::text_height());
            }
    EXPECT_GT(lit, 20);
    auto dir = test::scratch_dir();
    write_png(dir / "t.png", img);
    EXPECT_GT(std::filesystem::file_size(dir / "t.png"), 50u);
}

// Large buffers are 2 MiB-aligned (the unit of a transparent huge page) from kHugePageBufferBytes
// on, smaller ones plain; every size, zero included, gives writable storage of that size.
TEST(LargeBuffer, LargeOnesAreAlignedToHugePagesAndEverySizeIsUsable) {
    for (std::size_t count : {std::size_t(0), std::size_t(1), std::size_t(1000), kHugePageBufferBytes / 4 + 3}) {
        LargeBuffer<float> b = allocate_large<float>(count);
        ASSERT_NE(b.get(), nullptr) << count;
        for (std::size_t i = 0; i < count; i += 4096) b[i] = float(i);
        if (count > 0) b[count - 1] = 1.0f;
        if (count * sizeof(float) >= kHugePageBufferBytes) {
            EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b.get()) % (std::uintptr_t(2) << 20), 0u) << count;
        }
    }
}

}  // namespace
}  // namespace slf
