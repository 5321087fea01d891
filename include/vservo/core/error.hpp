// vservo/core/error.hpp - exceptions thrown at the API boundary (setup, loading), never in a loop.
#pragma once

#include <stdexcept>
#include <string>

namespace vservo {

/// Bad input detected while setting something up: a model parameter out of range, an
/// inconsistent size, a degenerate geometry. The message names the parameter and the reason.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// An index outside its range, given to an accessor (a programming error): the message names the
/// function, the index and the valid range, e.g. "SerialArm::joint: i = 40 is not in 0..5".
/// A std::out_of_range (Python: IndexError).
class IndexError : public std::out_of_range {
 public:
  using std::out_of_range::out_of_range;
};

/// Throws IndexError when i is not in [0, n): "<what>: <name> = <i> is not in 0..<n - 1>".
[[noreturn]] void throwIndexError(const char* what, const char* name, long i, long n);
/// Checks 0 <= i < n (throws IndexError otherwise) and returns i.
inline int checkedIndex(const char* what, const char* name, long i, long n) {
  if (i < 0 || i >= n) throwIndexError(what, name, i, n);
  return static_cast<int>(i);
}

/// A scenario file that cannot be used. what() is "file:line:column: field: reason".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, int line, int column, std::string field, std::string reason);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& field() const { return field_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string field_;
  std::string reason_;
};

}  // namespace vservo
