#include "slf/core/atomic_file.h"

#include "slf/core/error.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include <unistd.h>

namespace slf {

namespace fs = std::filesystem;

void ensure_parent_directory(const fs::path& path) {
    fs::path parent = path.parent_path();
    if (parent.empty()) return;
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent))
        throw Error(parent.string(), "a writable directory", ec ? ec.message() : "not a directory");
}

AtomicFile::AtomicFile(fs::path target) : m_target(std::move(target)) {
    static std::atomic<unsigned> counter{0};
    ensure_parent_directory(m_target);
    std::string name = fmt::format(".{}.tmp{}-{}{}", m_target.stem().string(), ::getpid(),
                                   counter.fetch_add(1), m_target.extension().string());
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
