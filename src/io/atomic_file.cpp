#include "vservo/io/atomic_file.hpp"

#include "vservo/core/error.hpp"
#include "vservo/core/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <fstream>
#include <sstream>
#include <string>

namespace vservo {

void writeFileAtomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::string tmpl = (dir / ("." + path.filename().string() + ".XXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0)
    throw std::runtime_error("cannot create a temporary file in '" + dir.string() +
                             "': " + std::strerror(errno));
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    ::unlink(tmpl.c_str());
    throw std::runtime_error(std::string(what) + " '" + path.string() + "': " + reason);
  };
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0) fail("cannot set permissions of");
  if (::fsync(fd) != 0) fail("cannot flush");
  if (::close(fd) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw std::runtime_error("cannot close '" + path.string() + "': " + reason);
  }
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw std::runtime_error("cannot rename into '" + path.string() + "': " + reason);
  }
}

std::string readTextFile(const std::filesystem::path& path) {
  // Checked before anything is read: a FIFO would block, a device never end, and a file beyond
  // the limit (sweep.json, runs.csv, aggregate.json of the largest sweeps are far below it) is
  // not one of vservo's.
  constexpr std::uintmax_t kMaxTextFileBytes = 1ull << 30;
  if (const std::string why = whyNotARegularFile(path); !why.empty()) throw InvalidArgument("'" + path.string() + "': " + why);
  std::error_code ec;
  if (const std::uintmax_t bytes = std::filesystem::file_size(path, ec); !ec && bytes > kMaxTextFileBytes)
    throw InvalidArgument("'" + path.string() + "': too large (" + std::to_string(bytes) + " bytes, at most 1 GiB); not read");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument("cannot read '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace vservo
