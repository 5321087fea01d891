// vservo/experiments/trajectory_log.hpp - a table of per-step values of a run (written as
// trajectory.csv by io/results.hpp).
//
// Numeric columns plus one text column ("step_status" by default) whose values are static
// strings (string_view of literals), so that logging a row allocates nothing once reserved.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "vservo/core/error.hpp"

namespace vservo {

class TrajectoryLog {
 public:
  TrajectoryLog() = default;
  TrajectoryLog(std::vector<std::string> columns, std::string text_column = "step_status");

  /// Reserves storage for `rows` rows (call before the loop to avoid reallocation).
  void reserve(std::size_t rows);

  /// Appends a row and returns a pointer to its columns().size() values (initialised to NaN).
  double* addRow(std::string_view text = "ok");

  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return text_.size(); }
  std::size_t columnIndex(std::string_view name) const;  ///< throws std::out_of_range
  /// The value at row (0 .. rows() - 1) and column (0 .. columns().size() - 1, or a name);
  /// IndexError (a std::out_of_range, core/error.hpp) outside.
  double at(std::size_t row, std::size_t col) const {
    checkedIndex("TrajectoryLog::at", "row", static_cast<long>(row), static_cast<long>(rows()));
    checkedIndex("TrajectoryLog::at", "col", static_cast<long>(col), static_cast<long>(columns_.size()));
    return data_[row * columns_.size() + col];
  }
  double at(std::size_t row, std::string_view col) const { return at(row, columnIndex(col)); }
  /// The text of row 0 .. rows() - 1; IndexError outside.
  std::string_view text(std::size_t row) const {
    return text_[static_cast<std::size_t>(
        checkedIndex("TrajectoryLog::text", "row", static_cast<long>(row), static_cast<long>(rows())))];
  }
  const std::string& textColumn() const { return text_column_; }

 private:
  std::vector<std::string> columns_;
  std::string text_column_;
  std::vector<double> data_;
  std::vector<std::string_view> text_;
};

}  // namespace vservo
