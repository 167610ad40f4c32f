// Image outputs follow their extension (slf/core/image.h): PNG and JPEG written by their
// signatures, HDR extensions refused for 8-bit pictures, unknown extensions refused up front.
#include "slf/core/image.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

std::string head(const fs::path& p, std::size_t n) {
    std::ifstream in(p, std::ios::binary);
    std::string s(n, '\0');
    in.read(s.data(), static_cast<std::streamsize>(n));
    return s.substr(0, static_cast<std::size_t>(in.gcount()));
}

TEST(ImageOutput, FormatFollowsTheExtension) {
    EXPECT_EQ(image_format_of("a.png", "-o"), ImageFormat::Png);
    EXPECT_EQ(image_format_of("a.JPG", "-o"), ImageFormat::Jpeg);
    EXPECT_EQ(image_format_of("a.jpeg", "-o"), ImageFormat::Jpeg);
    EXPECT_EQ(image_format_of("dir.x/a.exr", "-o"), ImageFormat::Exr);
    EXPECT_EQ(image_format_of("a.hdr", "-o"), ImageFormat::Hdr);
    const std::string e = test::error_of([] { image_format_of("a.tif", "--output"); });
    EXPECT_NE(e.find("--output"), std::string::npos) << e;
    EXPECT_NE(e.find(".tif"), std::string::npos) << e;
    EXPECT_NE(test::error_of([] { image_format_of("noext", "-o"); }).find("no extension"), std::string::npos);
    EXPECT_NE(test::error_of([] { check_ldr_image_output("x.exr", "-o"); }).find("8-bit"), std::string::npos);
    EXPECT_NE(test::error_of([] { check_hdr_image_output("x.png", "--hdr"); }).find("HDR"), std::string::npos);
    EXPECT_EQ(test::error_of([] { check_ldr_image_output("x.jpeg", "-o"); }), "(no error)");
    EXPECT_EQ(test::error_of([] { check_hdr_image_output("x.hdr", "--hdr"); }), "(no error)");
}

TEST(ImageOutput, WritesPngAndJpegBySignature) {
    const fs::path dir = test::scratch_dir();
    Image8 img(7, 5, {200, 100, 50});
    write_image(dir / "a.png", img);
    write_image(dir / "a.jpg", img);
    write_image(dir / "b.JPEG", img);
    EXPECT_EQ(head(dir / "a.png", 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(head(dir / "a.jpg", 3), std::string("\xFF\xD8\xFF", 3));
    EXPECT_EQ(head(dir / "b.JPEG", 3), std::string("\xFF\xD8\xFF", 3));
    const std::vector<std::uint8_t> png = encode_png(img);
    EXPECT_EQ(png.size(), fs::file_size(dir / "a.png"));
    EXPECT_NE(test::error_of([&] { write_image(dir / "a.exr", img); }).find("8-bit"), std::string::npos);
    EXPECT_NE(test::error_of([&] { write_image(dir / "a.bmp", img); }).find(".bmp"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "a.exr"));
    EXPECT_FALSE(fs::exists(dir / "a.bmp"));
    EXPECT_TRUE(test::temporaries(dir).empty());
}

}  // namespace
}  // namespace slf
