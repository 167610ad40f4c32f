// Atomic output (docs/conventions.md, "Outputs"): write to a temporary file beside the target,
// then rename it over the target. A killed or failed run never leaves a half-written file under
// the final name.
#pragma once

#include <filesystem>
#include <string>

namespace slf {

class AtomicFile {
public:
    explicit AtomicFile(std::filesystem::path target);
    ~AtomicFile();  // removes the temporary file unless commit() succeeded
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    // Where to write: a unique temporary path in the target's directory (same extension, so
    // libraries that look at it are not confused).
    const std::filesystem::path& temp_path() const { return m_temp; }
    const std::filesystem::path& target() const { return m_target; }

    // Renames the temporary file onto the target. Throws slf::Error on failure.
    void commit();

private:
    std::filesystem::path m_target;
    std::filesystem::path m_temp;
    bool m_committed = false;
};

// Writes `bytes` to `path` atomically.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Creates the parent directory of `path` if needed; throws slf::Error when it cannot.
void ensure_parent_directory(const std::filesystem::path& path);

}  // namespace slf
