// Small file helpers shared by the modules: reading a whole text file, portable file names.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace slf {

// The bytes of `path`; throws slf::Error(path, "a readable file", the OS's reason).
std::string read_text_file(const std::filesystem::path& path);

// `name` as a portable file-name stem: [A-Za-z0-9._+-] kept, every other byte '_' (so an
// object, mesh or image name gives the same file name wherever it is written).
std::string portable_file_name(std::string_view name);

}  // namespace slf
