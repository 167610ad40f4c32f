// An 8-bit PNG read back for the image comparisons of the render and viewer tests (stb_image;
// its one implementation is in test_cli_render.cpp).
#pragma once

#include <filesystem>
#include <vector>

namespace slf::test {

// RGB, 3 bytes per pixel row by row, and its size; empty when the file cannot be read.
std::vector<unsigned char> load_png(const std::filesystem::path& p, int& w, int& h);

}  // namespace slf::test
