// io/atomic_file.hpp: result files are written whole or not at all (a failed write leaves the
// previous content and no temporary file behind), and read whole with the input checks.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"

namespace fs = std::filesystem;
using namespace vservo;

namespace {

fs::path freshDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("vservo_atomic_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

int entries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST(AtomicFile, WritesTheWholeContentReplacesTheOldAndLeavesNoTemporary) {
  const fs::path dir = freshDir("write");
  const fs::path f = dir / "summary.json";
  std::string big(3 << 20, 'x');  // several write() calls' worth
  big[12345] = '\0';              // bytes as they are, NUL included
  writeFileAtomically(f, big);
  EXPECT_EQ(readTextFile(f), big);
  writeFileAtomically(f, "{}\n");
  EXPECT_EQ(readTextFile(f), "{}\n");
  EXPECT_EQ(entries(dir), 1) << "only the file itself: no temporary left";
  struct stat st {};
  ASSERT_EQ(::stat(f.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  fs::remove_all(dir.parent_path());
}

TEST(AtomicFile, AFailedWriteKeepsTheOldFileAndNamesThePath) {
  const fs::path dir = freshDir("fail");
  const fs::path f = dir / "runs.csv";
  writeFileAtomically(f, "old\n");
  // The target is a folder: the rename fails after the temporary was written.
  const fs::path folder = dir / "is_a_folder";
  fs::create_directories(folder / "inside");
  try {
    writeFileAtomically(folder, "new\n");
    FAIL() << "renaming over a non-empty folder succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(folder.string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries(dir), 2) << "runs.csv and the folder, no temporary";
  // A folder that does not exist: nothing can be created.
  EXPECT_THROW(writeFileAtomically(dir / "no" / "such" / "x.json", "x"), std::runtime_error);
  EXPECT_EQ(readTextFile(f), "old\n");
  fs::remove_all(dir.parent_path());
}

TEST(AtomicFile, ReadRefusesWhatIsNotARegularFileByName) {
  const fs::path dir = freshDir("read");
  try {
    readTextFile(dir);
    FAIL() << "a folder was read";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder, not a file"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
  }
  const fs::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(readTextFile(fifo), InvalidArgument) << "a FIFO is refused before it is opened (no hang)";
  EXPECT_THROW(readTextFile(dir / "missing.json"), InvalidArgument);
  const fs::path empty = dir / "empty";
  std::ofstream(empty).close();
  EXPECT_EQ(readTextFile(empty), "");
  fs::remove_all(dir.parent_path());
}
