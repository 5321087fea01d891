// The output-folder checks of `vservo run`, `vservo calibrate` and `vservo track` (one rule:
// refuse a folder with results or other files unless --overwrite; prove it writable before the
// work starts).
#pragma once

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <unistd.h>

namespace vservo::app {

inline std::string checkOutputFolder(const std::filesystem::path& out, bool overwrite,
                                     std::initializer_list<const char*> result_files) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) return "'" + out.string() + "' exists and is not a folder";
    if (!overwrite) {
      for (const char* f : result_files)
        if (fs::exists(out / f, ec)) return "'" + out.string() + "' already holds results (" + f + "); pass --overwrite to replace them";
      for (const auto& e : fs::directory_iterator(out, ec))
        return "'" + out.string() + "' is not empty (it holds '" + e.path().filename().string() +
               "'); pass --overwrite to write the results into it";
    }
    return {};
  }
  fs::path p = out.has_parent_path() ? out.parent_path() : fs::path(".");
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  if (!p.empty() && !fs::is_directory(p, ec)) return "'" + p.string() + "' is not a folder";
  return {};
}

inline std::string prepareOutputFolder(const std::filesystem::path& out, bool& created) {
  namespace fs = std::filesystem;
  std::error_code ec;
  created = !fs::exists(out, ec);
  if (created && !fs::create_directories(out, ec) && ec) return "cannot create '" + out.string() + "': " + ec.message();
  std::string probe = (out / ".vservo-write-test.XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) {
    const std::string why = std::strerror(errno);
    if (created) fs::remove(out, ec);
    return "'" + out.string() + "' is not writable: " + why;
  }
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

}  // namespace vservo::app
