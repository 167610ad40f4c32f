// Checkpoints of tiled jobs (the bake's texel and pixel grids): a header naming the job, then one
// record per finished tile, appended and flushed as tiles finish, so that a killed job rerun
// with the same settings resumes from its last finished tile (docs/file-formats.md, "Scene
// files": an internal format tied to the exact settings).
//
// Layout (little-endian): CheckpointHeader {"SLFCKPT1", identity u64, width, height, tile,
// reserved u32, floats_per_item u64}, then records {"TILE" u32, tile index u32, value count u64,
// values f32[count], FNV-1a 64 of (index, values) u64}. A header for other settings discards the
// file; a torn or corrupt record ends the file there (it is cut off and the tiles after it are
// recomputed).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace slf {

struct CheckpointHeader {
    char magic[8];
    std::uint64_t identity;
    std::uint32_t width, height, tile, reserved;
    std::uint64_t floats_per_item;
};

class Checkpoint {
public:
    // The checkpoint of a width x height job in tile x tile tiles, floats_per_item values per item,
    // identity: a hash of every setting the values depend on.
    Checkpoint(std::filesystem::path path, std::uint64_t identity, int width, int height, int tile, std::size_t floats_per_item);
    ~Checkpoint();
    Checkpoint(const Checkpoint&) = delete;
    Checkpoint& operator=(const Checkpoint&) = delete;

    // Reads the finished tiles into `data` (width x height x floats_per_item, marking `done`,
    // one flag per tile), drops a torn tail and opens the file for appending. tile_items[t]:
    // the item indices (y * width + x) of tile t, in record order. Returns the tiles resumed.
    // Throws slf::Error when the file cannot be read or written.
    std::size_t resume(std::vector<float>& data, std::vector<std::uint8_t>& done,
                       const std::vector<std::vector<std::uint32_t>>& tile_items);
    // Appends the record of finished tile t (values of its items in tile_items order) and flushes.
    void append(std::uint32_t t, const std::vector<float>& values);

private:
    static std::uint64_t record_sum(std::uint32_t t, const float* v, std::size_t n);
    void write(const void* p, std::size_t n);
    void flush();

    std::filesystem::path m_path;
    std::size_t m_floats_per_item = 0;
    CheckpointHeader m_header{};
    std::FILE* m_file = nullptr;
};

}  // namespace slf
