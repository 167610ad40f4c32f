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

// The header bytes of one file and a cursor over them. Every read checks that it stays inside
// the bytes read; its error names what ran past the end.
struct HeaderCursor {
    std::string where;
    std::uint64_t file_bytes = 0;
    std::vector<char> bytes;
    std::size_t pos = 0;
    std::size_t max_name = 31;  // attribute and type names: 31 bytes, 255 with the long-names flag

    void need(std::size_t count, const std::string& what) const {
        const std::size_t n = bytes.size();
        if (count > n - pos)
            throw Error(where, fmt::format("a readable OpenEXR file whose header's {} lies inside the file ({} bytes)", what, file_bytes),
                        fmt::format("it runs {} bytes past the end", count - (n - pos)));
    }
    std::uint32_t u32(const std::string& what) {
        need(4, what);
        std::uint32_t v;
        std::memcpy(&v, bytes.data() + pos, 4);
        pos += 4;
        return v;
    }
    std::int32_t i32_at(std::size_t at) const {
        std::int32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    }
    // A null-terminated name of at most max_name characters.
    std::string name(const std::string& what) {
        const std::size_t limit = std::min(bytes.size() - pos, max_name + 1);
        const void* end = std::memchr(bytes.data() + pos, 0, limit);
        if (!end)
            throw Error(where,
                        fmt::format("a readable OpenEXR file ({} of at most {} characters, terminated inside the file)", what, max_name),
                        "an unterminated or longer one");
        const char* first = bytes.data() + pos;
        std::string s(first, static_cast<std::size_t>(static_cast<const char*>(end) - first));
        pos += s.size() + 1;
        return s;
    }
};

// The file's first bytes, at most kMaxHeaderBytes of them: headers are a small prefix of any
// sane file, so reading no more bounds the scan.
HeaderCursor read_header_bytes(const std::filesystem::path& path) {
    HeaderCursor in;
    in.where = path.string();
    std::error_code ec;
    in.file_bytes = std::filesystem::file_size(path, ec);
    if (ec) throw Error(in.where, "a readable file", ec.message());
    constexpr std::uint64_t kMaxHeaderBytes = std::uint64_t(64) << 20;
    std::ifstream file(path, std::ios::binary);
    in.bytes.resize(static_cast<std::size_t>(std::min(in.file_bytes, kMaxHeaderBytes)));
    file.read(in.bytes.data(), static_cast<std::streamsize>(in.bytes.size()));
    if (!file) throw Error(in.where, "a readable file", "a read error");
    return in;
}

// Reads the magic number and the version field; returns the version (its flags in the high
// bits) and sets the cursor's name limit from them.
std::uint32_t read_magic_and_version(HeaderCursor& in) {
    const std::size_t n = in.bytes.size();
    if (n < 8 || in.u32("magic number") != kMagic)
        throw Error(in.where, "a readable OpenEXR file (magic number 76 2f 31 01)", n < 8 ? "a file too short for one" : "other bytes");
    const std::uint32_t version = in.u32("version");
    if ((version & 0xff) != 2) throw Error(in.where, "a readable OpenEXR file (file version 2)", std::to_string(version & 0xff));
    in.max_name = (version & kFlagLongNames) ? kMaxNameBytes : 31;
    return version;
}

// One attribute of a header: its name and type (and both as printable), its declared size and
// where its value starts in the file's bytes.
struct Attribute {
    std::string name, shown, type, shown_type;
    std::uint32_t size = 0;
    std::size_t value = 0;
};

// What the size checks need of one part's header.
struct PartHeader {
    bool has_window = false, tiled = false, deep = false;
    std::int64_t wx0 = 0, wy0 = 0, wx1 = -1, wy1 = -1;  // dataWindow
    int compression = 0;
    std::uint32_t tile_x = 1, tile_y = 1;
    std::int64_t chunk_count = -1;  // -1: no chunkCount attribute
    double bytes_per_pixel = 0;     // of the channels (chlist), subsampling counted
};

// Reads an attribute's name, type and size, checks that the declared size lies within the file
// and moves the cursor past the value.
Attribute read_attribute(HeaderCursor& in) {
    Attribute a;
    a.name = in.name("attribute names");
    a.shown = printable(a.name);
    a.type = in.name(fmt::format("the type name of attribute '{}'", a.shown));
    a.shown_type = printable(a.type);
    a.size = in.u32(fmt::format("size of attribute '{}'", a.shown));
    const std::size_t n = in.bytes.size();
    if (a.size > n - in.pos)
        throw Error(in.where,
                    fmt::format("a readable OpenEXR file whose attribute '{}' ({}) lies within the file ({} bytes)", a.shown,
                                a.shown_type, in.file_bytes),
                    fmt::format("a declared size of {} bytes, {} past the end", a.size, a.size - (n - in.pos)));
    a.value = in.pos;
    in.pos += a.size;
    return a;
}

// An attribute whose value is not as long as its size says: OpenEXR reads what the type says,
// not what `size` says, so a mismatch would shift the rest of the header under it (and make it
// read sizes out of attribute values).
[[noreturn]] void throw_size_mismatch(const HeaderCursor& in, const Attribute& a, const std::string& why) {
    throw Error(in.where,
                fmt::format("a readable OpenEXR file whose attribute '{}' ({}) is as long as it declares ({} bytes)", a.shown,
                            a.shown_type, a.size),
                why);
}

// A chlist value, {name \0, pixel type i32, pLinear u8, 3 reserved, xSampling i32, ySampling i32}
// ... \0, fills exactly its size; adds each channel's bytes per pixel to `bytes_per_pixel`.
void check_channel_list(const HeaderCursor& in, const Attribute& a, double& bytes_per_pixel) {
    std::size_t c = a.value;
    const std::size_t end = a.value + a.size;
    for (;;) {
        const void* z = c < end ? std::memchr(in.bytes.data() + c, 0, end - c) : nullptr;
        if (!z) throw_size_mismatch(in, a, "channels that run past it");
        const std::size_t name_end = static_cast<std::size_t>(static_cast<const char*>(z) - in.bytes.data());
        if (name_end == c) break;  // the list's terminating empty name
        if (name_end - c > kMaxNameBytes) throw_size_mismatch(in, a, "a channel name longer than 255 bytes");
        c = name_end + 1;
        if (end - c < 16) throw_size_mismatch(in, a, "channels that run past it");
        const std::int32_t pixel_type = in.i32_at(c), xs = in.i32_at(c + 8), ys = in.i32_at(c + 12);
        c += 16;
        const double sampling = double(std::max(1, xs)) * double(std::max(1, ys));
        bytes_per_pixel += (pixel_type == 1 ? 2.0 : 4.0) / sampling;
    }
    if (c + 1 != end) throw_size_mismatch(in, a, "channels that end before it does");
}

// A stringvector value, {length i32, bytes} ..., fills exactly its size: OpenEXR sizes each
// string from its length.
void check_string_vector(const HeaderCursor& in, const Attribute& a) {
    std::size_t c = a.value;
    const std::size_t end = a.value + a.size;
    while (c < end) {
        if (end - c < 4) throw_size_mismatch(in, a, "a string length that runs past it");
        const std::int32_t length = in.i32_at(c);
        c += 4;
        if (length < 0 || static_cast<std::size_t>(length) > end - c)
            throw_size_mismatch(in, a, fmt::format("a string of {} bytes", length));
        c += static_cast<std::size_t>(length);
    }
}

// Checks that the attribute's value is as long as OpenEXR will read it: fixed-size types, and
// the variable-size types whose length OpenEXR takes from the value (chlist, stringvector,
// floatvector, preview); refuses idmanifest. A chlist adds to `bytes_per_pixel`.
void check_attribute_value(const HeaderCursor& in, const Attribute& a, double& bytes_per_pixel) {
    const std::string& type = a.type;
    if (const std::size_t fixed = fixed_value_bytes(type); fixed && fixed != a.size)
        throw_size_mismatch(in, a, fmt::format("a {} holds {} bytes", type, fixed));
    if (type == "chlist") {
        check_channel_list(in, a, bytes_per_pixel);
    } else if (type == "stringvector") {
        check_string_vector(in, a);
    } else if (type == "floatvector") {
        // OpenEXR 3.1 reads size / 4 floats: a size that is not a multiple of 4 leaves
        // its last bytes to be read as the next attribute's name, type and size.
        if (a.size % 4 != 0) throw_size_mismatch(in, a, fmt::format("{} floats and {} bytes more", a.size / 4, a.size % 4));
    } else if (type == "idmanifest") {
        // Refused whatever its size: Debian's OpenEXR 3.1.5 reads an 8-byte uncompressed
        // size and then size - 4 bytes of data, 4 bytes past the declared end, so the rest
        // of the header desynchronises under it and OpenEXR sizes buffers from other bytes
        // (fuzz_slf_exr: a 275-byte file made it allocate and clear 825 MB, and one of 2.7 KB
        // allocate 1.8 GB). Other OpenEXR versions read a 4-byte size, so no one size is
        // right; slfkit never writes the attribute.
        throw Error(in.where,
                    "a readable OpenEXR file without an 'idmanifest' attribute (OpenEXR 3.1 reads it 4 bytes past its declared size)",
                    fmt::format("attribute '{}' of type idmanifest", a.shown));
    } else if (type == "preview") {
        // width u32, height u32, then 4 bytes per pixel.
        if (a.size < 8) throw_size_mismatch(in, a, "no preview size");
        std::uint32_t pw, ph;
        std::memcpy(&pw, in.bytes.data() + a.value, 4);
        std::memcpy(&ph, in.bytes.data() + a.value + 4, 4);
        if (8 + 4 * std::uint64_t(pw) * ph != a.size) throw_size_mismatch(in, a, fmt::format("a {} x {} preview", pw, ph));
    }
}

// Takes from the attribute what the size checks need: the data window, the compression, the
// tile size, the declared chunk count and the part type (tiled, deep).
void record_part_attribute(const HeaderCursor& in, const Attribute& a, PartHeader& part) {
    const std::string& attr = a.name;
    const std::string& type = a.type;
    const std::size_t value = a.value;
    if (attr == "dataWindow" && type == "box2i" && a.size == 16) {
        part.has_window = true;
        part.wx0 = in.i32_at(value), part.wy0 = in.i32_at(value + 4), part.wx1 = in.i32_at(value + 8), part.wy1 = in.i32_at(value + 12);
    } else if (attr == "compression" && type == "compression" && a.size == 1) {
        part.compression = static_cast<unsigned char>(in.bytes[value]);
    } else if (attr == "tiles" && type == "tiledesc" && a.size == 9) {
        part.tiled = true;
        std::memcpy(&part.tile_x, in.bytes.data() + value, 4);
        std::memcpy(&part.tile_y, in.bytes.data() + value + 4, 4);
    } else if (attr == "chunkCount" && type == "int" && a.size == 4) {
        part.chunk_count = in.i32_at(value);
    } else if (attr == "type" && type == "string") {
        const std::string part_type(in.bytes.data() + value, a.size);
        part.tiled = part_type == "tiledimage" || part_type == "deeptile";
        part.deep = part_type.rfind("deep", 0) == 0;
    }
}

// Walks one header's attributes, from the cursor (at a non-null byte) to past the header's
// terminating null byte.
PartHeader scan_part_header(HeaderCursor& in, std::uint32_t version, bool multi_part) {
    PartHeader part;
    part.tiled = (version & kFlagTiled) && !multi_part;
    part.deep = version & kFlagDeep;
    std::size_t attributes = 0;
    while (in.bytes[in.pos] != 0) {
        if (++attributes > kMaxAttributesPerHeader)
            throw Error(in.where, fmt::format("a readable OpenEXR file (at most {} attributes per header)", kMaxAttributesPerHeader),
                        "more");
        const Attribute a = read_attribute(in);
        check_attribute_value(in, a, part.bytes_per_pixel);
        record_part_attribute(in, a, part);
        in.need(1, "end");
    }
    ++in.pos;  // the header's terminating null byte
    return part;
}

// What the headers declare, summed over the parts.
struct DeclaredSizes {
    double chunk_table_bytes = 0;  // chunk offset tables
    double least_pixel_bytes = 0;  // pixels compressed as far as their compression can
    double pixel_bytes_total = 0;  // pixels uncompressed
};

// Adds one part's chunk offset table and pixels to `sizes`.
void add_part_sizes(const PartHeader& part, DeclaredSizes& sizes) {
    if (part.has_window && part.wx1 >= part.wx0 && part.wy1 >= part.wy0) {
        const double w = double(part.wx1 - part.wx0 + 1), h = double(part.wy1 - part.wy0 + 1);
        // The larger of the declared chunkCount (multi-part) and the count the window implies:
        // OpenEXR sizes its offset tables from either.
        double chunks = part.tiled ? std::ceil(w / std::max<std::uint32_t>(1, part.tile_x)) *
                                         std::ceil(h / std::max<std::uint32_t>(1, part.tile_y))
                                   : std::ceil(h / lines_per_chunk(part.compression));
        if (part.chunk_count >= 0) chunks = std::max(chunks, double(part.chunk_count));
        sizes.chunk_table_bytes += chunks * 8;
        if (!part.deep) {
            const double pixel_bytes = w * h * part.bytes_per_pixel;
            sizes.pixel_bytes_total += pixel_bytes;
            sizes.least_pixel_bytes += pixel_bytes / max_expansion(part.compression);
        }
    } else if (part.chunk_count > 0) {
        sizes.chunk_table_bytes += double(part.chunk_count) * 8;
    }
}

// Refuses headers whose chunk offset tables, or tables and least compressed pixels, need more
// bytes than the file has after the headers.
void check_declared_sizes(const HeaderCursor& in, const DeclaredSizes& sizes, std::uint64_t pixel_bytes) {
    const std::uint64_t file_bytes = in.file_bytes;
    const double rest = double(file_bytes - in.pos);
    if (sizes.chunk_table_bytes > rest)
        throw Error(
            in.where,
            fmt::format("a readable OpenEXR file whose chunk offset tables fit in it ({} bytes after the headers)", file_bytes - in.pos),
            fmt::format("headers declaring {:.0f} bytes of them", sizes.chunk_table_bytes));
    if (sizes.chunk_table_bytes + sizes.least_pixel_bytes > rest)
        throw Error(
            in.where,
            fmt::format("a readable OpenEXR file whose pixels its {} bytes can hold (data windows and channels "
                        "within what its compression can expand to)",
                        file_bytes),
            fmt::format("headers declaring {} bytes of pixels, at least {:.0f} bytes compressed", pixel_bytes, sizes.least_pixel_bytes));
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

namespace {

ExrScan scan_headers(HeaderCursor& in) {
    const std::uint32_t version = read_magic_and_version(in);
    const bool multi_part = version & kFlagMultiPart;

    ExrScan scan;
    scan.file_bytes = in.file_bytes;
    DeclaredSizes sizes;
    for (;;) {
        in.need(1, "end");
        if (in.bytes[in.pos] == 0) {
            // A null byte where a header would start: the end of a multi-part header list.
            if (!multi_part || scan.parts == 0)
                throw Error(in.where, "a readable OpenEXR file (headers with attributes)", "an empty header");
            ++in.pos;
            break;
        }
        const PartHeader part = scan_part_header(in, version, multi_part);
        ++scan.parts;
        add_part_sizes(part, sizes);
        if (!multi_part) break;
    }
    scan.pixel_bytes = static_cast<std::uint64_t>(std::min(sizes.pixel_bytes_total, 1.8e19));
    check_declared_sizes(in, sizes, scan.pixel_bytes);
    return scan;
}

}  // namespace

ExrScan scan_exr_headers(const std::filesystem::path& path) {
    HeaderCursor in = read_header_bytes(path);
    return scan_headers(in);
}

ExrScan scan_exr_header_bytes(std::string_view bytes, const std::string& where) {
    HeaderCursor in;
    in.where = where;
    in.file_bytes = bytes.size();
    in.bytes.assign(bytes.begin(), bytes.end());
    return scan_headers(in);
}

}  // namespace slf::exr
