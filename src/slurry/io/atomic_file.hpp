#pragma once
// Files are written whole or not at all: into a temporary name beside the target, then renamed.
#include <filesystem>
#include <string_view>

namespace slurry {

void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace slurry
