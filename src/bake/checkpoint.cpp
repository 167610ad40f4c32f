#include "slf/bake/checkpoint.h"
#include "slf/core/hash.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/progress.h"

#include <cerrno>
#include <cstring>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr char kCheckpointMagic[8] = {'S', 'L', 'F', 'C', 'K', 'P', 'T', '1'};
constexpr std::uint32_t kTileMagic = 0x454c4954u;  // "TILE"

}  // namespace

Checkpoint::Checkpoint(fs::path path, std::uint64_t identity, int width, int height, int tile, std::size_t floats_per_item)
    : m_path(std::move(path)), m_floats_per_item(floats_per_item) {
    std::memcpy(m_header.magic, kCheckpointMagic, 8);
    m_header.identity = identity;
    m_header.width = static_cast<std::uint32_t>(width);
    m_header.height = static_cast<std::uint32_t>(height);
    m_header.tile = static_cast<std::uint32_t>(tile);
    m_header.floats_per_item = floats_per_item;
}

Checkpoint::~Checkpoint() {
    if (m_file) std::fclose(m_file);
}

std::size_t Checkpoint::resume(std::vector<float>& data, std::vector<std::uint8_t>& done,
                               const std::vector<std::vector<std::uint32_t>>& tile_items) {
    std::size_t resumed = 0;
    std::error_code ec;
    std::uint64_t good_end = 0;
    bool usable = false;
    if (fs::exists(m_path, ec)) {
        std::FILE* in = std::fopen(m_path.c_str(), "rb");
        if (!in) throw Error(m_path.string(), "a readable checkpoint", std::strerror(errno));
        CheckpointHeader h{};
        if (std::fread(&h, sizeof h, 1, in) == 1 && std::memcmp(&h, &m_header, sizeof h) == 0) {
            usable = true;
            good_end = sizeof h;
            std::vector<float> buf;
            for (;;) {
                std::uint32_t head[2];
                std::uint64_t count = 0, sum = 0;
                if (std::fread(head, sizeof head, 1, in) != 1 || head[0] != kTileMagic) break;
                if (std::fread(&count, sizeof count, 1, in) != 1) break;
                const std::uint32_t t = head[1];
                // The count is checked against the job before anything is allocated from it.
                if (t >= tile_items.size() || t >= done.size() || count != tile_items[t].size() * m_floats_per_item) break;
                buf.resize(count);
                if (count && std::fread(buf.data(), sizeof(float), count, in) != count) break;
                if (std::fread(&sum, sizeof sum, 1, in) != 1) break;
                if (sum != record_sum(t, buf.data(), count)) break;
                const auto& items = tile_items[t];
                for (std::size_t k = 0; k < items.size(); ++k)
                    std::memcpy(&data[static_cast<std::size_t>(items[k]) * m_floats_per_item], &buf[k * m_floats_per_item],
                                m_floats_per_item * sizeof(float));
                if (!done[t]) ++resumed;
                done[t] = 1;
                good_end = static_cast<std::uint64_t>(std::ftell(in));
            }
        }
        std::fclose(in);
        if (usable) fs::resize_file(m_path, good_end, ec);
        else progress_message(fmt::format("{}: checkpoint is for other settings; starting over", m_path.string()));
    }
    ensure_parent_directory(m_path);
    m_file = std::fopen(m_path.c_str(), usable ? "ab" : "wb");
    if (!m_file) throw Error(m_path.string(), "a writable checkpoint file", std::strerror(errno));
    if (!usable) write(&m_header, sizeof m_header);
    flush();
    return resumed;
}

void Checkpoint::append(std::uint32_t t, const std::vector<float>& values) {
    std::uint32_t head[2] = {kTileMagic, t};
    std::uint64_t count = values.size(), sum = record_sum(t, values.data(), values.size());
    write(head, sizeof head);
    write(&count, sizeof count);
    write(values.data(), values.size() * sizeof(float));
    write(&sum, sizeof sum);
    flush();
}

std::uint64_t Checkpoint::record_sum(std::uint32_t t, const float* v, std::size_t n) {
    return fnv1a(fnv1a(kFnv1aOffset, &t, sizeof t), v, n * sizeof(float));
}

void Checkpoint::write(const void* p, std::size_t n) {
    if (n && std::fwrite(p, 1, n, m_file) != n) throw Error(m_path.string(), "a successful checkpoint write", std::strerror(errno));
}

void Checkpoint::flush() {
    if (std::fflush(m_file) != 0) throw Error(m_path.string(), "a successful checkpoint write", std::strerror(errno));
}

}  // namespace slf
