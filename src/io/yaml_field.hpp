// Private: a YAML node with the path and file it came from, so every check can say
// "file:line:column: field: reason". Used by the scenario parsers only.
#pragma once

#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "vservo/core/format.hpp"
#include "vservo/core/types.hpp"

namespace vservo::yaml {

class Field {
 public:
  Field(const std::string* file, YAML::Node node, std::string path);
  Field(const Field&) = default;
  // YAML::Node::operator= writes through to the document; rebind instead.
  Field& operator=(const Field& o) {
    file_ = o.file_;
    node_.reset(o.node_);
    path_ = o.path_;
    return *this;
  }

  [[noreturn]] void fail(const std::string& reason) const;
  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  const std::string& file() const { return *file_; }

  bool isMap() const { return node_.IsMap(); }
  bool isSequence() const { return node_.IsSequence(); }
  bool isScalar() const { return node_.IsScalar(); }

  /// Requires a mapping whose keys are all in `allowed` and appear once.
  void expectKeys(std::initializer_list<std::string_view> allowed) const;
  void expectKeys(const std::vector<std::string_view>& allowed) const;

  /// Required child: "missing required field" names it.
  Field at(std::string_view key) const;
  /// Optional child.
  std::optional<Field> find(std::string_view key) const;
  bool has(std::string_view key) const { return find(key).has_value(); }

  std::size_t size() const;  ///< sequence length (requires a sequence)
  Field operator[](std::size_t i) const;

  double number() const;  ///< finite number
  double positive() const;
  double nonNegative() const;
  double inRange(double lo, double hi) const;  ///< lo <= x <= hi
  double positiveAtMost(double hi) const;      ///< 0 < x <= hi
  long integer() const;
  long integerAtLeast(long lo) const;
  long integerInRange(long lo, long hi) const;  ///< lo <= n <= hi (use it for every int field)
  bool boolean() const;
  std::string text() const;
  std::string oneOf(std::initializer_list<std::string_view> choices) const;

  std::vector<double> numbers(std::size_t expected_size) const;  ///< 0: any non-empty length
  Vector2d vec2() const;
  Vector3d vec3() const;
  /// A sequence of rows of `cols` numbers each, as a cols x n matrix, n >= min_rows; `what` names
  /// the rows in the message ("expected at least 3 points, got 2").
  Eigen::MatrixXd matrixColumns(std::size_t cols, std::size_t min_rows, const std::string& what) const;
  /// The same with exactly `rows` rows ("expected 4 offsets (one per motor), got 3"), whether
  /// there are too few or too many.
  Eigen::MatrixXd matrixColumnsExactly(std::size_t cols, std::size_t rows, const std::string& what) const;

 private:
  const std::string* file_;
  YAML::Node node_;
  std::string path_;
};

using ::vservo::formatNumber;  // core/format.hpp: %g, no trailing zeros

/// Parses YAML text; syntax errors become ScenarioError with the line of the problem.
Field parseDocument(const std::string* file, const std::string& text);

/// Reports a model-level validation message "a.b.c: reason" at the deepest node of that path
/// that exists in the document (so the line number points at the offending field). The path is
/// relative to `root` (which need not be the document's root: its own path is prefixed).
[[noreturn]] void failAtPath(const Field& root, const std::string& message);

// Helpers with defaults.
double numberOr(const Field& parent, std::string_view key, double fallback);
double positiveOr(const Field& parent, std::string_view key, double fallback);
double nonNegativeOr(const Field& parent, std::string_view key, double fallback);
long integerOr(const Field& parent, std::string_view key, long fallback, long min_value);
long integerOr(const Field& parent, std::string_view key, long fallback, long min_value, long max_value);
bool booleanOr(const Field& parent, std::string_view key, bool fallback);

}  // namespace vservo::yaml
