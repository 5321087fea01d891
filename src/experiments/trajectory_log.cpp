#include "vservo/experiments/trajectory_log.hpp"
#include "vservo/core/units.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace vservo {

TrajectoryLog::TrajectoryLog(std::vector<std::string> columns, std::string text_column)
    : columns_(std::move(columns)), text_column_(std::move(text_column)) {}

void TrajectoryLog::reserve(std::size_t rows) {
  data_.reserve(rows * columns_.size());
  text_.reserve(rows);
}

double* TrajectoryLog::addRow(std::string_view text) {
  const std::size_t start = data_.size();
  data_.resize(start + columns_.size(), kNaN);
  text_.push_back(text);
  return data_.data() + start;
}

std::size_t TrajectoryLog::columnIndex(std::string_view name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw std::out_of_range("trajectory has no column '" + std::string(name) + "'");
}

}  // namespace vservo
