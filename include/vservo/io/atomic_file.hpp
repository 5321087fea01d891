// vservo/io/atomic_file.hpp - result files are written whole or not at all, and read whole.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace vservo {

/// Writes `content` to a temporary file in the same directory, flushes it to disk and renames
/// it over `path`: a reader (or an interrupted run) never sees a half-written file.
/// Throws std::runtime_error naming the path on failure; the temporary is removed.
void writeFileAtomically(const std::filesystem::path& path, std::string_view content);

/// The whole content of a regular file of at most 1 GiB (bytes as they are). Throws InvalidArgument
/// naming the path when it is not a regular file (a FIFO, a folder, ...), is larger, or cannot be read.
std::string readTextFile(const std::filesystem::path& path);

}  // namespace vservo
