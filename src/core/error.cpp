#include "vservo/core/error.hpp"

#include <sstream>

#include "vservo/core/text.hpp"

namespace vservo {

namespace {
std::string formatScenarioError(const std::string& file, int line, int column,
                                const std::string& field, const std::string& reason) {
  std::ostringstream msg;
  msg << file;
  if (line > 0) {
    msg << ':' << line;
    if (column > 0) msg << ':' << column;
  }
  msg << ": ";
  if (!field.empty()) msg << field << ": ";
  msg << reason;
  // The file, the field and the reason may echo the user's text (a name, a path, a key): one
  // printable line, with control and bidirectional characters and invalid bytes escaped.
  return printableText(msg.str());
}
}  // namespace

void throwIndexError(const char* what, const char* name, long i, long n) {
  std::ostringstream msg;
  msg << what << ": " << name << " = " << i << " is not in ";
  if (n > 0)
    msg << "0.." << n - 1;
  else
    msg << "the empty range";
  throw IndexError(msg.str());
}

ScenarioError::ScenarioError(std::string file, int line, int column, std::string field,
                             std::string reason)
    : std::runtime_error(formatScenarioError(file, line, column, field, reason)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

}  // namespace vservo
