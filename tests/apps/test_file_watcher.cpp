// slf view's reload of changed files (apps/viewer/file_watcher.h): which changes are reported and
// when, driven through an injected stat function (no clock, no sleeps), and stat_file on real
// files replaced the way slfkit's writers replace them.
#include "test_util.h"

#include "../../apps/viewer/file_watcher.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>

namespace slf {
namespace {

using viewer::FileStamp;
using viewer::FileWatcher;
using viewer::PollSchedule;
namespace fs = std::filesystem;

// A fake file system: a stamp per path, edited by the test between polls.
struct FakeFiles {
    std::map<std::string, FileStamp> stamps;
    FileWatcher::StatFn stat() {
        return [this](const fs::path& p) {
            const auto it = stamps.find(p.string());
            return it == stamps.end() ? FileStamp{} : it->second;
        };
    }
    void write(const std::string& path, std::uint64_t size, std::int64_t mtime, std::uint64_t inode = 1) {
        stamps[path] = FileStamp{true, mtime, size, inode};
    }
};

using Paths = std::vector<fs::path>;

TEST(FileWatcher, NothingChangedReportsNothing) {
    FakeFiles f;
    f.write("a.slfc", 100, 1);
    f.write("a.obj", 50, 1);
    FileWatcher w({"a.slfc", "a.obj"}, f.stat());
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(w.poll().empty());
}

TEST(FileWatcher, AnAtomicReplaceIsReportedOnceAtTheSecondPoll) {
    FakeFiles f;
    f.write("a.slfc", 100, 1, 7);
    FileWatcher w({"a.slfc"}, f.stat());
    f.write("a.slfc", 120, 2, 8);          // renamed over: new inode, time and size at once
    EXPECT_TRUE(w.poll().empty());         // seen changing
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});  // unchanged since: settled
    EXPECT_TRUE(w.poll().empty());         // reported once
    EXPECT_TRUE(w.poll().empty());
}

TEST(FileWatcher, AFileStillBeingWrittenWaitsUntilItStopsChanging) {
    FakeFiles f;
    f.write("a.slfc", 100, 1);
    FileWatcher w({"a.slfc"}, f.stat());
    f.write("a.slfc", 0, 2);  // truncated by a writer that writes in place
    EXPECT_TRUE(w.poll().empty());
    for (std::uint64_t size = 10; size <= 60; size += 10) {  // growing between polls
        f.write("a.slfc", size, 2 + static_cast<std::int64_t>(size));
        EXPECT_TRUE(w.poll().empty()) << size;
    }
    f.write("a.slfc", 60, 62, 1);  // the same stamp as the last poll saw
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});
}

TEST(FileWatcher, OnlyTheTimeOrOnlyTheInodeChangingIsAChange) {
    FakeFiles f;
    f.write("a.slfc", 100, 1, 1);
    FileWatcher w({"a.slfc"}, f.stat());
    f.write("a.slfc", 100, 5, 1);  // rewritten in place with the same size
    w.poll();
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});
    f.write("a.slfc", 100, 5, 2);  // replaced within the time stamp's resolution
    w.poll();
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});
}

TEST(FileWatcher, AMissingFileIsReportedWhenItReappearsAndSettles) {
    FakeFiles f;
    f.write("a.slfc", 100, 1);
    FileWatcher w({"a.slfc"}, f.stat());
    f.stamps.erase("a.slfc");  // deleted before being written again
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(w.poll().empty());
    f.write("a.slfc", 100, 9);
    EXPECT_TRUE(w.poll().empty());
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});
}

TEST(FileWatcher, FilesChangingTogetherAreReportedTogetherOnceAllSettle) {
    FakeFiles f;
    f.write("scene.json", 10, 1);
    f.write("a.slfc", 100, 1);
    f.write("b.slfc", 100, 1);
    FileWatcher w({"scene.json", "a.slfc", "b.slfc"}, f.stat());
    f.write("b.slfc", 200, 2);
    EXPECT_TRUE(w.poll().empty());
    f.write("scene.json", 12, 3);  // b settled, but the manifest is moving: wait for both
    EXPECT_TRUE(w.poll().empty());
    EXPECT_EQ(w.poll(), (Paths{"scene.json", "b.slfc"}));  // in the order watched
}

TEST(FileWatcher, AReportedChangeIsNotReportedAgainUntilTheNextChange) {
    // The viewer's read of a reported file may fail (a corrupt file): it is not tried at every
    // poll, only when the file changes again.
    FakeFiles f;
    f.write("a.slfc", 100, 1);
    FileWatcher w({"a.slfc"}, f.stat());
    f.write("a.slfc", 33, 2);
    w.poll();
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(w.poll().empty());
    f.write("a.slfc", 100, 3);
    w.poll();
    EXPECT_EQ(w.poll(), Paths{"a.slfc"});
}

TEST(FileWatcher, EmptyAndRepeatedPathsAreWatchedOnceAndWatchReplacesTheSet) {
    FakeFiles f;
    f.write("a.slfc", 100, 1);
    f.write("c.slfc", 100, 1);
    FileWatcher w({"a.slfc", "", "c.slfc", "a.slfc"}, f.stat());  // a package's meshes may repeat
    EXPECT_EQ(w.files(), (Paths{"a.slfc", "c.slfc"}));
    f.write("c.slfc", 1, 2);
    w.watch({"a.slfc", "c.slfc"});  // the stamps of now are the shown ones
    EXPECT_TRUE(w.poll().empty());
    EXPECT_TRUE(w.poll().empty());
}

TEST(FileWatcher, RealFilesReplacedByRenameAndRewritten) {
    const fs::path dir = test::scratch_dir();
    const fs::path file = dir / "a.slfc";
    std::ofstream(file) << "first";
    FileWatcher w({file});
    EXPECT_TRUE(w.poll().empty());
    // A writer's temporary renamed over the file (same size; maybe the same mtime tick): the
    // inode differs.
    std::ofstream(dir / ".a.slfc.tmp") << "secnd";
    fs::rename(dir / ".a.slfc.tmp", file);
    EXPECT_TRUE(w.poll().empty());
    EXPECT_EQ(w.poll(), Paths{file});
    // Rewritten in place, longer.
    std::ofstream(file, std::ios::app) << " and more";
    EXPECT_TRUE(w.poll().empty());
    EXPECT_EQ(w.poll(), Paths{file});
    EXPECT_FALSE(viewer::stat_file(dir / "none").exists);
}

TEST(PollSchedule, EveryFrameOrEveryInterval) {
    PollSchedule every(0, 0);
    EXPECT_TRUE(every.due(0));
    EXPECT_TRUE(every.due(0));
    PollSchedule half(0.5, 10);
    EXPECT_FALSE(half.due(10.2));
    EXPECT_TRUE(half.due(10.5));
    EXPECT_FALSE(half.due(10.9));
    EXPECT_TRUE(half.due(11.0));
}

}  // namespace
}  // namespace slf
