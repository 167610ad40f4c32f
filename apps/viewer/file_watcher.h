// slf view's reload of changed files: which of the files the window shows have changed
// on disk and settled, so that they are read again. Header-only, no GL: tests/render drives it
// with an injected stat function.
//
// A file's stamp is its modification time (ns), size and inode: an atomic replace (slfkit's
// writers write a temporary and rename it over the file) changes the inode even when the time
// and size come out equal. A change is reported once it has settled: the stamp seen by one poll()
// is seen unchanged by the next, so a file still being written (a `cp` in progress, whose size or
// time moves between polls) waits; a missing file (deleted, about to be written again) is not
// reported until it reappears and settles. A reported stamp is taken as the shown one whether the
// caller's reload succeeds or not: a file that fails to read is tried again on its next change,
// not at every poll.
#pragma once

#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace slf::viewer {

struct FileStamp {
    bool exists = false;
    std::int64_t mtime_ns = 0;
    std::uint64_t size = 0, inode = 0;
    bool operator==(const FileStamp&) const = default;
};

inline FileStamp stat_file(const std::filesystem::path& path) {
    struct ::stat st {};
    if (::stat(path.c_str(), &st) != 0) return {};
    FileStamp s;
    s.exists = true;
    s.mtime_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
    s.size = static_cast<std::uint64_t>(st.st_size);
    s.inode = static_cast<std::uint64_t>(st.st_ino);
    return s;
}

class FileWatcher {
public:
    using StatFn = std::function<FileStamp(const std::filesystem::path&)>;

    FileWatcher() = default;
    // The stamps of `files` now are the shown ones: take them before reading the files, so that a
    // change during the read is reported by a later poll (and read again).
    explicit FileWatcher(std::vector<std::filesystem::path> files, StatFn stat = stat_file) : m_stat(std::move(stat)) {
        watch(std::move(files));
    }

    // Replaces the watched set (e.g. after a scene package's manifest named other files; empty
    // paths and repeats are left out); the stamps of now are the shown ones.
    void watch(std::vector<std::filesystem::path> files) {
        m_files.clear();
        for (auto& f : files) {
            if (f.empty() || std::any_of(m_files.begin(), m_files.end(), [&](const Entry& e) { return e.path == f; })) continue;
            const FileStamp s = m_stat(f);
            m_files.push_back({std::move(f), s, s});
        }
    }

    // One look at every file. Returns the files whose change has settled since they were last
    // reported (or watched), in the order given; none while any watched file is still changing,
    // so that files written together (a package's manifest and its .slfc) are reported together.
    std::vector<std::filesystem::path> poll() {
        bool moving = false;
        for (Entry& e : m_files) {
            const FileStamp s = m_stat(e.path);
            if (!(s == e.seen)) {
                e.seen = s;
                moving = true;
            }
        }
        std::vector<std::filesystem::path> changed;
        if (moving) return changed;
        for (Entry& e : m_files) {
            if (e.seen == e.shown || !e.seen.exists) continue;
            e.shown = e.seen;
            changed.push_back(e.path);
        }
        return changed;
    }

    std::vector<std::filesystem::path> files() const {
        std::vector<std::filesystem::path> v;
        for (const Entry& e : m_files) v.push_back(e.path);
        return v;
    }

private:
    struct Entry {
        std::filesystem::path path;
        FileStamp shown, seen;
    };
    StatFn m_stat = stat_file;
    std::vector<Entry> m_files;
};

// When the viewer polls: every `interval_s` seconds of its clock (0: every frame, what the tests'
// scripted replacements use so that the frame a change shows in is fixed).
class PollSchedule {
public:
    explicit PollSchedule(double interval_s, double now_s) : m_interval(interval_s), m_last(now_s) {}
    bool due(double now_s) {
        if (m_interval > 0 && now_s - m_last < m_interval) return false;
        m_last = now_s;
        return true;
    }

private:
    double m_interval, m_last;
};

}  // namespace slf::viewer
