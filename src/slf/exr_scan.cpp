// A bounded scan of OpenEXR headers before OpenEXR reads them (docs/file-formats.md, "Limits").
//
// OpenEXR sizes its attribute buffers, chunk offset tables and (through our readers) pixel
// buffers from what a header declares. A small file that declares a huge string attribute or a
// huge data window makes it allocate gigabytes before it notices the file is short. The scan
// walks the same structure (OpenEXR file layout, "Technical Introduction to OpenEXR", 2013,
// section "Header") within the file's bytes and refuses such files first.
#include "slf/slf/exr_util.h"

#include "slf/core/memory_limit.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

namespace slf::exr {

namespace {

constexpr std::uint32_t kMagic = 20000630;  // 76 2f 31 01
constexpr std::uint32_t kFlagTiled = 0x200, kFlagLongNames = 0x400, kFlagDeep = 0x800, kFlagMultiPart = 0x1000;
constexpr std::size_t kMaxNameBytes = 255;
constexpr std::size_t kMaxAttributesPerHeader = 4096;

// OpenEXR compression ids (ImfCompression.h) and lines per scanline chunk.
int lines_per_chunk(int compression) {
    switch (compression) {
    case 0:
    case 1:
    case 2: return 1;  // none, rle, zips
    case 3:
    case 5: return 16;  // zip, pxr24
    case 4:
    case 6:
    case 7:
    case 8: return 32;   // piz, b44, b44a, dwaa
    case 9: return 256;  // dwab
    default: return 1;
    }
}

// The bytes OpenEXR 3.1 reads for a value of a fixed-size attribute type, whatever the header
// declares (it reads the type's fields, not `size` bytes); 0: a variable-size or unknown type.
std::size_t fixed_value_bytes(const std::string& type) {
    static const std::pair<const char*, std::size_t> kTypes[] = {{"box2i", 16},
                                                                 {"box2f", 16},
                                                                 {"v2i", 8},
                                                                 {"v2f", 8},
                                                                 {"v2d", 16},
                                                                 {"v3i", 12},
                                                                 {"v3f", 12},
                                                                 {"v3d", 24},
                                                                 {"int", 4},
                                                                 {"float", 4},
                                                                 {"double", 8},
                                                                 {"compression", 1},
                                                                 {"lineOrder", 1},
                                                                 {"envmap", 1},
                                                                 {"deepImageState", 1},
                                                                 {"tiledesc", 9},
                                                                 {"chromaticities", 32},
                                                                 {"keycode", 28},
                                                                 {"timecode", 8},
                                                                 {"rational", 8},
                                                                 {"m33f", 36},
                                                                 {"m44f", 64},
                                                                 {"m33d", 72},
                                                                 {"m44d", 128}};
    for (const auto& [name, bytes] : kTypes)
        if (type == name) return bytes;
    return 0;
}

// A name from the file as it appears in a message: bytes outside printable ASCII as \xNN, so
// that an error line stays one line of text.
std::string printable(const std::string& name) {
    std::string out;
    for (const unsigned char c : name) out += c >= 0x20 && c < 0x7f ? std::string(1, static_cast<char>(c)) : fmt::format("\\x{:02x}", c);
    return out;
}

}  // namespace

double max_expansion(int compression) {
    // Measured on constant (all-zero) 4096^2 RGB images with OpenEXR 3.1 and doubled, except
    // zlib, whose format caps it at 1032:1: none 1, rle 62, zip 979, piz 404, pxr24 1284, b44a 10,
    // dwaa 7498, dwab 23475.
    switch (compression) {
    case 0: return 1.0;
    case 1: return 128.0;
    case 2:
    case 3: return 1100.0;
    case 4: return 1024.0;
    case 5: return 2800.0;
    case 6:
    case 7: return 64.0;
    case 8: return 16384.0;
    case 9: return 65536.0;
    default: return 65536.0;
    }
}

ExrScan scan_exr_headers(const std::filesystem::path& path) {
    const std::string where = path.string();
    std::error_code ec;
    const std::uint64_t file_bytes = std::filesystem::file_size(path, ec);
    if (ec) throw Error(where, "a readable file", ec.message());
    // Headers are a small prefix of any sane file; reading at most this much bounds the scan.
    constexpr std::uint64_t kMaxHeaderBytes = std::uint64_t(64) << 20;
    std::ifstream in(path, std::ios::binary);
    std::vector<char> bytes(static_cast<std::size_t>(std::min(file_bytes, kMaxHeaderBytes)));
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!in) throw Error(where, "a readable file", "a read error");
    const std::size_t n = bytes.size();
    std::size_t pos = 0;
    auto need = [&](std::size_t count, const std::string& what) {
        if (count > n - pos)
            throw Error(where, fmt::format("a readable OpenEXR file whose header's {} lies inside the file ({} bytes)", what, file_bytes),
                        fmt::format("it runs {} bytes past the end", count - (n - pos)));
    };
    auto u32 = [&](const std::string& what) {
        need(4, what);
        std::uint32_t v;
        std::memcpy(&v, bytes.data() + pos, 4);
        pos += 4;
        return v;
    };
    auto i32_at = [&](std::size_t at) {
        std::int32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    };
    if (n < 8 || u32("magic number") != kMagic)
        throw Error(where, "a readable OpenEXR file (magic number 76 2f 31 01)", n < 8 ? "a file too short for one" : "other bytes");
    const std::uint32_t version = u32("version");
    if ((version & 0xff) != 2) throw Error(where, "a readable OpenEXR file (file version 2)", std::to_string(version & 0xff));
    const bool multi_part = version & kFlagMultiPart;
    const std::size_t max_name = (version & kFlagLongNames) ? kMaxNameBytes : 31;
    auto name = [&](const std::string& what) {
        const std::size_t limit = std::min(n - pos, max_name + 1);
        const void* end = std::memchr(bytes.data() + pos, 0, limit);
        if (!end)
            throw Error(where,
                        fmt::format("a readable OpenEXR file ({} of at most {} characters, terminated inside the file)", what, max_name),
                        "an unterminated or longer one");
        const char* first = bytes.data() + pos;
        std::string s(first, static_cast<std::size_t>(static_cast<const char*>(end) - first));
        pos += s.size() + 1;
        return s;
    };

    ExrScan scan;
    scan.file_bytes = file_bytes;
    double chunk_table_bytes = 0, least_pixel_bytes = 0, pixel_bytes_total = 0;
    for (;;) {
        need(1, "end");
        if (bytes[pos] == 0) {
            // A null byte where a header would start: the end of a multi-part header list.
            if (!multi_part || scan.parts == 0)
                throw Error(where, "a readable OpenEXR file (headers with attributes)", "an empty header");
            ++pos;
            break;
        }
        bool has_window = false, tiled = (version & kFlagTiled) && !multi_part, deep = version & kFlagDeep;
        std::int64_t wx0 = 0, wy0 = 0, wx1 = -1, wy1 = -1;
        int compression = 0;
        std::uint32_t tile_x = 1, tile_y = 1;
        std::int64_t chunk_count = -1;
        double bytes_per_pixel = 0;
        std::size_t attributes = 0;
        while (bytes[pos] != 0) {
            if (++attributes > kMaxAttributesPerHeader)
                throw Error(where, fmt::format("a readable OpenEXR file (at most {} attributes per header)", kMaxAttributesPerHeader),
                            "more");
            const std::string attr = name("attribute names");
            const std::string shown = printable(attr);
            const std::string type = name(fmt::format("the type name of attribute '{}'", shown));
            const std::string shown_type = printable(type);
            const std::uint32_t size = u32(fmt::format("size of attribute '{}'", shown));
            if (size > n - pos)
                throw Error(where,
                            fmt::format("a readable OpenEXR file whose attribute '{}' ({}) lies within the file ({} bytes)", shown,
                                        shown_type, file_bytes),
                            fmt::format("a declared size of {} bytes, {} past the end", size, size - (n - pos)));
            const std::size_t value = pos;
            pos += size;
            // OpenEXR reads what the type says, not what `size` says: a mismatch would shift the
            // rest of the header under it (and make it read sizes out of attribute values).
            auto mismatch = [&](const std::string& why) {
                throw Error(where,
                            fmt::format("a readable OpenEXR file whose attribute '{}' ({}) is as long as it declares ({} bytes)", shown,
                                        shown_type, size),
                            why);
            };
            if (const std::size_t fixed = fixed_value_bytes(type); fixed && fixed != size)
                mismatch(fmt::format("a {} holds {} bytes", type, fixed));
            if (type == "chlist") {
                // {name \0, pixel type i32, pLinear u8, 3 reserved, xSampling i32, ySampling i32} ... \0
                std::size_t c = value;
                const std::size_t end = value + size;
                for (;;) {
                    const void* z = c < end ? std::memchr(bytes.data() + c, 0, end - c) : nullptr;
                    if (!z) mismatch("channels that run past it");
                    const std::size_t name_end = static_cast<std::size_t>(static_cast<const char*>(z) - bytes.data());
                    if (name_end == c) break;  // the list's terminating empty name
                    if (name_end - c > kMaxNameBytes) mismatch("a channel name longer than 255 bytes");
                    c = name_end + 1;
                    if (end - c < 16) mismatch("channels that run past it");
                    const std::int32_t pixel_type = i32_at(c), xs = i32_at(c + 8), ys = i32_at(c + 12);
                    c += 16;
                    const double sampling = double(std::max(1, xs)) * double(std::max(1, ys));
                    bytes_per_pixel += (pixel_type == 1 ? 2.0 : 4.0) / sampling;
                }
                if (c + 1 != end) mismatch("channels that end before it does");
            } else if (type == "stringvector") {
                // {length i32, bytes} ... filling `size`: OpenEXR sizes each string from its length.
                std::size_t c = value;
                const std::size_t end = value + size;
                while (c < end) {
                    if (end - c < 4) mismatch("a string length that runs past it");
                    const std::int32_t length = i32_at(c);
                    c += 4;
                    if (length < 0 || static_cast<std::size_t>(length) > end - c) mismatch(fmt::format("a string of {} bytes", length));
                    c += static_cast<std::size_t>(length);
                }
            } else if (type == "floatvector") {
                // OpenEXR 3.1 reads size / 4 floats: a size that is not a multiple of 4 leaves
                // its last bytes to be read as the next attribute's name, type and size.
                if (size % 4 != 0) mismatch(fmt::format("{} floats and {} bytes more", size / 4, size % 4));
            } else if (type == "idmanifest") {
                // Refused whatever its size: Debian's OpenEXR 3.1.5 reads an 8-byte uncompressed
                // size and then size - 4 bytes of data, 4 bytes past the declared end, so the rest
                // of the header desynchronises under it and OpenEXR sizes buffers from other bytes
                // (fuzz_slf_exr: a 275-byte file made it allocate and clear 825 MB, and one of 2.7 KB
                // allocate 1.8 GB). Other OpenEXR versions read a 4-byte size, so no one size is
                // right; slfkit never writes the attribute.
                throw Error(
                    where,
                    "a readable OpenEXR file without an 'idmanifest' attribute (OpenEXR 3.1 reads it 4 bytes past its declared size)",
                    fmt::format("attribute '{}' of type idmanifest", shown));
            } else if (type == "preview") {
                // width u32, height u32, then 4 bytes per pixel.
                if (size < 8) mismatch("no preview size");
                std::uint32_t pw, ph;
                std::memcpy(&pw, bytes.data() + value, 4);
                std::memcpy(&ph, bytes.data() + value + 4, 4);
                if (8 + 4 * std::uint64_t(pw) * ph != size) mismatch(fmt::format("a {} x {} preview", pw, ph));
            }
            if (attr == "dataWindow" && type == "box2i" && size == 16) {
                has_window = true;
                wx0 = i32_at(value), wy0 = i32_at(value + 4), wx1 = i32_at(value + 8), wy1 = i32_at(value + 12);
            } else if (attr == "compression" && type == "compression" && size == 1) {
                compression = static_cast<unsigned char>(bytes[value]);
            } else if (attr == "tiles" && type == "tiledesc" && size == 9) {
                tiled = true;
                std::memcpy(&tile_x, bytes.data() + value, 4);
                std::memcpy(&tile_y, bytes.data() + value + 4, 4);
            } else if (attr == "chunkCount" && type == "int" && size == 4) {
                chunk_count = i32_at(value);
            } else if (attr == "type" && type == "string") {
                const std::string part_type(bytes.data() + value, size);
                tiled = part_type == "tiledimage" || part_type == "deeptile";
                deep = part_type.rfind("deep", 0) == 0;
            }
            need(1, "end");
        }
        ++pos;  // the header's terminating null byte
        ++scan.parts;
        if (has_window && wx1 >= wx0 && wy1 >= wy0) {
            const double w = double(wx1 - wx0 + 1), h = double(wy1 - wy0 + 1);
            // The larger of the declared chunkCount (multi-part) and the count the window implies:
            // OpenEXR sizes its offset tables from either.
            double chunks = tiled ? std::ceil(w / std::max<std::uint32_t>(1, tile_x)) * std::ceil(h / std::max<std::uint32_t>(1, tile_y))
                                  : std::ceil(h / lines_per_chunk(compression));
            if (chunk_count >= 0) chunks = std::max(chunks, double(chunk_count));
            chunk_table_bytes += chunks * 8;
            if (!deep) {
                const double pixel_bytes = w * h * bytes_per_pixel;
                pixel_bytes_total += pixel_bytes;
                least_pixel_bytes += pixel_bytes / max_expansion(compression);
            }
        } else if (chunk_count > 0) {
            chunk_table_bytes += double(chunk_count) * 8;
        }
        if (!multi_part) break;
    }
    scan.pixel_bytes = static_cast<std::uint64_t>(std::min(pixel_bytes_total, 1.8e19));
    const double rest = double(file_bytes - pos);
    if (chunk_table_bytes > rest)
        throw Error(
            where,
            fmt::format("a readable OpenEXR file whose chunk offset tables fit in it ({} bytes after the headers)", file_bytes - pos),
            fmt::format("headers declaring {:.0f} bytes of them", chunk_table_bytes));
    if (chunk_table_bytes + least_pixel_bytes > rest)
        throw Error(
            where,
            fmt::format("a readable OpenEXR file whose pixels its {} bytes can hold (data windows and channels "
                        "within what its compression can expand to)",
                        file_bytes),
            fmt::format("headers declaring {} bytes of pixels, at least {:.0f} bytes compressed", scan.pixel_bytes, least_pixel_bytes));
    return scan;
}

}  // namespace slf::exr
