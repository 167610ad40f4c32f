#include "slf/core/atomic_file.h"

#include "slf/core/error.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include <csignal>
#include <cstdlib>

#include <signal.h>
#include <unistd.h>

namespace slf {

namespace fs = std::filesystem;

void ensure_parent_directory(const fs::path& path) {
    fs::path parent = path.parent_path();
    if (parent.empty()) return;
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent)) throw Error(parent.string(), "a writable directory", ec ? ec.message() : "not a directory");
}

namespace {

// Removes `.STEM.tmpPID-N.EXT` files of the same target left by processes that no longer run
// (a kill -9 during the final write): kill(pid, 0) fails with ESRCH for them. Best effort.
void remove_stale_temporaries(const fs::path& target) {
    const std::string prefix = "." + target.stem().string() + ".tmp", ext = target.extension().string();
    std::error_code ec;
    const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.size() <= prefix.size() + ext.size() || name.rfind(prefix, 0) != 0 ||
            name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
            continue;
        const std::string middle = name.substr(prefix.size(), name.size() - prefix.size() - ext.size());  // PID-N
        const auto dash = middle.find('-');
        if (dash == std::string::npos || dash == 0) continue;
        char* end = nullptr;
        const long pid = std::strtol(middle.c_str(), &end, 10);
        if (end != middle.c_str() + dash || pid <= 0 || pid == ::getpid()) continue;
        if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove(entry.path(), ec);
    }
}

}  // namespace

AtomicFile::AtomicFile(fs::path target) : m_target(std::move(target)) {
    static std::atomic<unsigned> counter{0};
    ensure_parent_directory(m_target);
    remove_stale_temporaries(m_target);
    std::string name = fmt::format(".{}.tmp{}-{}{}", m_target.stem().string(), ::getpid(), counter.fetch_add(1),
                                   m_target.extension().string());
    m_temp = m_target.parent_path() / name;
}

AtomicFile::~AtomicFile() {
    if (!m_committed) {
        std::error_code ec;
        fs::remove(m_temp, ec);
    }
}

void AtomicFile::commit() {
    std::error_code ec;
    fs::rename(m_temp, m_target, ec);
    if (ec) throw Error(m_target.string(), "a writable location", ec.message());
    m_committed = true;
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
    AtomicFile file(path);
    {
        std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
        if (!out) throw Error(path.string(), "a writable file", std::strerror(errno));
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) throw Error(path.string(), "a successful write", std::strerror(errno));
    }
    file.commit();
}

}  // namespace slf
