// The vocabulary every layer shares (include/vservo/core/): number formatting, text checks, the
// regular-file check, commands, statuses, images and measurements. Each test states the contract
// the header documents and fails when it is broken.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "vservo/core/command.hpp"
#include "vservo/core/files.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/image.hpp"
#include "vservo/core/measurement.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/text.hpp"
#include "vservo/core/units.hpp"

namespace fs = std::filesystem;
using namespace vservo;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("vservo_test_core_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

}  // namespace

// ---- core/format.hpp ----

TEST(FormatNumber, ShortestSignificantDigitsAndTheNonFiniteWords) {
  EXPECT_EQ(formatNumber(0.0), "0");
  EXPECT_EQ(formatNumber(-0.0), "0");
  EXPECT_EQ(formatNumber(0.1), "0.1");
  EXPECT_EQ(formatNumber(1.0 / 3.0), "0.333333");
  EXPECT_EQ(formatNumber(1.0 / 3.0, 3), "0.333");
  EXPECT_EQ(formatNumber(123456789.0, 4), "1.235e+08");
  EXPECT_EQ(formatNumber(kNaN), "nan");
  EXPECT_EQ(formatNumber(kInf), "inf");
  EXPECT_EQ(formatNumber(-kInf), "-inf");
  EXPECT_EQ(formatNumber(2.5, "mm"), "2.5 mm");
}

TEST(FormatNumber, SignificantDigitsAreClampedToOneAndSeventeen) {
  EXPECT_EQ(formatNumber(0.123, 0), "0.1");
  EXPECT_EQ(formatNumber(0.123, -5), "0.1");
  // 17 significant digits round-trip any double; more are not asked of snprintf.
  const double v = 0.1 + 0.2;
  EXPECT_EQ(std::stod(formatNumber(v, 40)), v);
  EXPECT_EQ(formatNumber(v, 40), formatNumber(v, 17));
}

// ---- core/text.hpp ----

TEST(Utf8, ValidTextAndTheFirstInvalidByteOffset) {
  EXPECT_TRUE(isValidUtf8(""));
  EXPECT_TRUE(isValidUtf8("plain ascii"));
  EXPECT_TRUE(isValidUtf8("\xC3\xA9t\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"));  // été € 😀
  EXPECT_EQ(firstInvalidUtf8("ab\xFF" "cd"), 2u);
  EXPECT_EQ(firstInvalidUtf8("ok\xC3"), 2u);                 // truncated two-byte sequence
  EXPECT_EQ(firstInvalidUtf8("\xC0\xAF"), 0u);               // overlong '/'
  EXPECT_EQ(firstInvalidUtf8("x\xED\xA0\x80"), 1u);          // UTF-16 surrogate U+D800
  EXPECT_EQ(firstInvalidUtf8("\xF4\x90\x80\x80"), 0u);       // above U+10FFFF
  EXPECT_EQ(firstInvalidUtf8("\xE2\x82"), 0u);               // truncated three-byte sequence
}

TEST(PrintableText, EscapesControlsBidiOverridesAndInvalidBytesKeepsLetters) {
  EXPECT_EQ(printableText("a\nb\tc\rd"), "a\\nb\\tc\\rd");
  EXPECT_EQ(printableText(std::string("x\x01y\x7F", 4)), "x\\x01y\\x7F");
  EXPECT_EQ(printableText("evil\xE2\x80\xAEtxt"), "evil\\u202Etxt");  // right-to-left override
  EXPECT_EQ(printableText("a\xFF" "b"), "a\\xFFb");
  EXPECT_EQ(printableText("caf\xC3\xA9"), "caf\xC3\xA9");
  const std::string out = printableText(std::string("\x00\x1B[31m", 6));
  EXPECT_TRUE(isValidUtf8(out));
  for (char ch : out) EXPECT_GE(static_cast<unsigned char>(ch), 0x20u) << out;
}

// ---- core/files.hpp ----

TEST(WhyNotARegularFile, NamesWhatThePathIsInstead) {
  const fs::path dir = scratch("files");
  fs::create_directories(dir);
  const fs::path file = dir / "a.yaml";
  std::ofstream(file) << "x: 1\n";
  EXPECT_EQ(whyNotARegularFile(file), "");
  EXPECT_EQ(whyNotARegularFile(dir / "missing.yaml"), "no such file");
  EXPECT_EQ(whyNotARegularFile(dir), "is a folder, not a file");
  const fs::path fifo = dir / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(whyNotARegularFile(fifo), "is a FIFO (named pipe), not a file");
  EXPECT_EQ(whyNotARegularFile("/dev/null"), "is a device, not a file");
  const fs::path dangling = dir / "dangling";
  fs::create_symlink(dir / "nothing_here", dangling);
  EXPECT_EQ(whyNotARegularFile(dangling), "is a symbolic link to nothing (no such file)");
  const fs::path loop_a = dir / "loop_a";
  const fs::path loop_b = dir / "loop_b";
  fs::create_symlink(loop_b, loop_a);
  fs::create_symlink(loop_a, loop_b);
  EXPECT_EQ(whyNotARegularFile(loop_a), "is a symbolic link loop");
  const fs::path link = dir / "link.yaml";
  fs::create_symlink(file, link);
  EXPECT_EQ(whyNotARegularFile(link), "") << "a link to a regular file is followed";
  EXPECT_EQ(whyNotARegularFile(file / "below"), "no such file") << "a file used as a folder";

  const fs::path sock = dir / "sock";
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(sock.string().size(), sizeof addr.sun_path);
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  EXPECT_EQ(whyNotARegularFile(sock), "is a socket, not a file");
  ::close(fd);
  fs::remove_all(dir.parent_path());
}

// ---- core/command.hpp ----

TEST(Command, SizeMustMatchTheKind) {
  EXPECT_TRUE(Command::zero(CommandKind::CameraTwist).sizeValid());
  EXPECT_FALSE(Command::zero(CommandKind::CameraTwist, 3).sizeValid());
  EXPECT_FALSE(Command::zero(CommandKind::CameraAcceleration, 8).sizeValid());
  EXPECT_TRUE(Command::zero(CommandKind::JointVelocity, 1).sizeValid());
  EXPECT_TRUE(Command::zero(CommandKind::JointAcceleration, kMaxCommandSize).sizeValid());
  Command empty = Command::zero(CommandKind::JointVelocity, 1);
  empty.value.resize(0);
  EXPECT_FALSE(empty.sizeValid());
}

TEST(Command, TwistOfAShortCommandIsAllNanNeverStaleValues) {
  Command c = Command::cameraTwist((Twist() << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).finished());
  EXPECT_EQ(c.twist(), (Twist() << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6).finished());
  c.value.conservativeResize(3);
  EXPECT_TRUE(c.twist().array().isNaN().all());
  EXPECT_FALSE(Command::zero(CommandKind::JointVelocity, 7).twist().allFinite());
}

TEST(Command, KindsAndTheirSets) {
  EXPECT_EQ(Command::cameraAcceleration(Twist::Ones()).kind, CommandKind::CameraAcceleration);
  const CommandKinds arm{CommandKind::CameraTwist, CommandKind::JointVelocity};
  EXPECT_TRUE(arm.contains(CommandKind::JointVelocity));
  EXPECT_FALSE(arm.contains(CommandKind::JointAcceleration));
  EXPECT_TRUE(arm.containsAll({CommandKind::CameraTwist}));
  EXPECT_FALSE(arm.containsAll({CommandKind::CameraTwist, CommandKind::CameraAcceleration}));
  EXPECT_TRUE(arm.containsAll(CommandKinds{}));
  EXPECT_TRUE(CommandKinds{}.empty());
  EXPECT_FALSE(arm.empty());
  Command nan = Command::cameraTwist(Twist::Constant(kNaN));
  EXPECT_FALSE(nan.allFinite());
  nan.setZero();
  EXPECT_TRUE(nan.allFinite());
  EXPECT_EQ(nan.value.norm(), 0.0);
  std::set<std::string_view> names;
  for (CommandKind k : {CommandKind::CameraTwist, CommandKind::CameraAcceleration, CommandKind::JointVelocity,
                        CommandKind::JointAcceleration})
    names.insert(toString(k));
  EXPECT_EQ(names.size(), 4u) << "every kind has its own name";
}

// ---- core/status.hpp ----

TEST(Status, EveryStepStatusMapsToTheRunStatusItsCommentNames) {
  EXPECT_EQ(runStatusFor(StepStatus::FeatureLost), RunStatus::FeatureLost);
  EXPECT_EQ(runStatusFor(StepStatus::JointLimit), RunStatus::JointLimit);
  EXPECT_EQ(runStatusFor(StepStatus::JointSpeedLimit), RunStatus::JointLimit);
  EXPECT_EQ(runStatusFor(StepStatus::WorkspaceLimit), RunStatus::WorkspaceLimit);
  for (StepStatus s : {StepStatus::Singular, StepStatus::NotFinite, StepStatus::KinematicsFailed,
                       StepStatus::InvalidInput})
    EXPECT_EQ(runStatusFor(s), RunStatus::Failed) << toString(s);
  EXPECT_EQ(runStatusFor(StepStatus::StaleImage), RunStatus::StaleImage);
  EXPECT_EQ(runStatusFor(StepStatus::DeadlineMissed), RunStatus::DeadlineMissed);
  EXPECT_EQ(runStatusFor(StepStatus::RobotSilent), RunStatus::RobotSilent);
  EXPECT_EQ(exitCodeFor(RunStatus::Converged), 0);
  EXPECT_EQ(exitCodeFor(RunStatus::MaxIterations), 1);
  EXPECT_EQ(exitCodeFor(RunStatus::Interrupted), 1);
}

TEST(Status, NamesAreDistinctSnakeCase) {
  auto snake = [](std::string_view s) {
    if (s.empty()) return false;
    for (char ch : s)
      if (!(ch == '_' || (ch >= 'a' && ch <= 'z'))) return false;
    return true;
  };
  std::set<std::string_view> step;
  for (int i = 0; i <= static_cast<int>(StepStatus::InvalidInput); ++i) {
    const std::string_view n = toString(static_cast<StepStatus>(i));
    EXPECT_TRUE(snake(n)) << n;
    step.insert(n);
  }
  EXPECT_EQ(step.size(), static_cast<std::size_t>(StepStatus::InvalidInput) + 1);
  std::set<std::string_view> run;
  for (int i = 0; i <= static_cast<int>(RunStatus::RobotSilent); ++i) {
    const std::string_view n = toString(static_cast<RunStatus>(i));
    EXPECT_TRUE(snake(n)) << n;
    run.insert(n);
  }
  EXPECT_EQ(run.size(), static_cast<std::size_t>(RunStatus::RobotSilent) + 1);
  std::set<std::string_view> ik;
  for (int i = 0; i <= static_cast<int>(IkStatus::InvalidInput); ++i) ik.insert(toString(static_cast<IkStatus>(i)));
  EXPECT_EQ(ik.size(), static_cast<std::size_t>(IkStatus::InvalidInput) + 1);
  EXPECT_NE(toString(SpeedLimitAction::Scale), toString(SpeedLimitAction::Stop));
}

// ---- core/image.hpp ----

TEST(Image, ValidateNamesTheFieldAndTheBytesAnImageNeeds) {
  Image im;
  EXPECT_TRUE(im.empty());
  EXPECT_EQ(im.validate(), "");
  im.resize(4, 3, 3);
  EXPECT_EQ(im.stride(), 12);
  EXPECT_EQ(im.pixels.size(), 36u);
  EXPECT_EQ(im.validate(), "");
  EXPECT_EQ(im.row(2) - im.data(), 24);
  im.pixels.resize(10);
  EXPECT_EQ(im.validate(), "pixels: 10 bytes, 4 x 3 x 3 needs 36");
  im.resize(4, 3, 2);
  EXPECT_EQ(im.validate(), "channels: must be 1 (grey) or 3 (BGR), not 2");
  im.width = -1;
  EXPECT_NE(im.validate().find("width, height: must be >= 0"), std::string::npos);
}

// ---- core/measurement.hpp ----

TEST(Measurements, ResizeMarksEverythingUnmeasuredUntilAnExtractorFillsIt) {
  Measurements m(3, 2);
  EXPECT_EQ(m.pointCount(), 3);
  EXPECT_EQ(m.lineCount(), 2);
  EXPECT_TRUE(m.uv.array().isNaN().all());
  EXPECT_TRUE(m.lines.array().isNaN().all());
  EXPECT_FALSE(m.allPointsOk());
  EXPECT_EQ(m.firstLostPoint(), 0);
  EXPECT_EQ(m.maxDepth(), 0.0) << "no finite depth";
  m.point_status = {FeatureStatus::Ok, FeatureStatus::Ok, FeatureStatus::OutOfView};
  EXPECT_EQ(m.firstLostPoint(), 2);
  m.point_status[2] = FeatureStatus::Ok;
  EXPECT_TRUE(m.allPointsOk());
  EXPECT_EQ(m.firstLostPoint(), -1);
  m.depth_m << 0.4, kNaN, 0.7;
  EXPECT_EQ(m.maxDepth(), 0.7);
  m.resize(1, 0);
  EXPECT_EQ(m.point_status.size(), 1u);
  EXPECT_EQ(m.point_status[0], FeatureStatus::NotFound);
  EXPECT_EQ(toString(FeatureStatus::BehindCamera), "behind_camera");
}

TEST(Measurements, HasSizeChecksEveryPerFeatureMemberAndFitToResizesOnlyOnAMismatch) {
  Measurements m(4, 2);
  EXPECT_TRUE(m.hasSize(4, 2));
  EXPECT_FALSE(m.hasSize(4, 3));
  EXPECT_FALSE(m.hasSize(3, 2));
  m.point_status.pop_back();  // counts still 4 x 2, one member shorter
  EXPECT_EQ(m.pointCount(), 4);
  EXPECT_FALSE(m.hasSize(4, 2));
  m.fitTo(4, 2);
  EXPECT_TRUE(m.hasSize(4, 2));
  m.uv.setZero();
  const double* storage = m.uv.data();
  m.fitTo(4, 2);  // already fitted: untouched, no reallocation
  EXPECT_EQ(m.uv.data(), storage);
  EXPECT_EQ(m.uv.norm(), 0.0);
  Measurements empty;
  EXPECT_TRUE(empty.hasSize(0, 0));
  empty.fitTo(2, 1);
  EXPECT_TRUE(empty.hasSize(2, 1));
}
