#include "vservo/io/trajectory_log.hpp"

#include <cmath>
#include <cstdio>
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
  data_.resize(start + columns_.size(), std::numeric_limits<double>::quiet_NaN());
  text_.push_back(text);
  return data_.data() + start;
}

std::size_t TrajectoryLog::columnIndex(std::string_view name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw std::out_of_range("trajectory has no column '" + std::string(name) + "'");
}

std::string TrajectoryLog::toCsv() const {
  std::string out;
  out.reserve((rows() + 1) * (columns_.size() * 14 + 16));
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c) out += ',';
    out += columns_[c];
  }
  if (!text_column_.empty()) out += "," + text_column_;
  out += '\n';
  char buf[40];
  for (std::size_t r = 0; r < rows(); ++r) {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      if (c) out += ',';
      const double v = at(r, c);
      if (std::isnan(v)) {
        out += "nan";
      } else {
        std::snprintf(buf, sizeof buf, "%.12g", v);
        out += buf;
      }
    }
    if (!text_column_.empty()) {
      out += ',';
      out += text_[r];
    }
    out += '\n';
  }
  return out;
}

}  // namespace vservo
