// What a path that should be a readable file actually is: the input checks of every file vservo
// reads (scenario, camera and tracking files, images for calibration, the report's inputs) say
// "is a FIFO" or "is a symbolic link loop" rather than "no such file", and never open a FIFO or a
// device, whose reading would block or never end.
#pragma once

#include <cerrno>
#include <filesystem>
#include <string>
#include <system_error>

namespace vservo {

/// "" when `path` is a regular file (after following symbolic links); otherwise why it cannot be
/// read as one, as a phrase that follows the path: "no such file", "is a folder, not a file",
/// "is a FIFO (named pipe), not a file", "is a symbolic link loop", "is a device, not a file",
/// "is a socket, not a file", "cannot be examined (Permission denied)".
inline std::string whyNotARegularFile(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec) {
    if (ec == std::errc::too_many_symbolic_link_levels) return "is a symbolic link loop";
    if (ec == std::errc::no_such_file_or_directory || ec == std::errc::not_a_directory) {
      std::error_code lec;
      if (fs::is_symlink(fs::symlink_status(path, lec))) return "is a symbolic link to nothing (no such file)";
      return "no such file";
    }
    return "cannot be examined (" + ec.message() + ")";
  }
  switch (st.type()) {
    case fs::file_type::regular: return "";
    case fs::file_type::not_found: return "no such file";
    case fs::file_type::directory: return "is a folder, not a file";
    case fs::file_type::fifo: return "is a FIFO (named pipe), not a file";
    case fs::file_type::block:
    case fs::file_type::character: return "is a device, not a file";
    case fs::file_type::socket: return "is a socket, not a file";
    default: return "is not a regular file";
  }
}

}  // namespace vservo
