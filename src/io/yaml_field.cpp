#include "yaml_field.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include "vservo/core/error.hpp"
#include "vservo/core/text.hpp"

namespace vservo::yaml {

namespace {

std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    default: return "nothing";
  }
}

std::string join(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

}  // namespace

Field::Field(const std::string* file, YAML::Node node, std::string path)
    : file_(file), node_(std::move(node)), path_(std::move(path)) {}

void Field::fail(const std::string& reason) const {
  int line = 0, column = 0;
  if (node_.IsDefined()) {
    const YAML::Mark m = node_.Mark();
    if (m.line >= 0) line = m.line + 1;
    if (m.column >= 0) column = m.column + 1;
  }
  throw ScenarioError(*file_, line, column, path_, reason);
}

void Field::expectKeys(std::initializer_list<std::string_view> allowed) const {
  expectKeys(std::vector<std::string_view>(allowed));
}

void Field::expectKeys(const std::vector<std::string_view>& allowed) const {
  if (!node_.IsMap()) fail("expected a mapping of fields, got " + describe(node_));
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    const YAML::Node& k = kv.first;
    if (!k.IsScalar()) Field(file_, k, path_).fail("field names must be plain words");
    const std::string key = k.Scalar();
    Field keyField(file_, k, join(path_, key));
    if (!seen.insert(key).second) keyField.fail("duplicate field (it appears more than once)");
    if (key == "<<")
      keyField.fail("YAML merge keys (<<) are not supported: write the fields out (anchors and aliases are fine)");
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string msg = "unknown field";
      std::string_view best;
      std::size_t best_d = 1000;
      for (auto a : allowed) {
        const std::size_t d = editDistance(key, a);
        if (d < best_d) best_d = d, best = a;
      }
      if (!best.empty() && best_d <= std::max<std::size_t>(2, key.size() / 3))
        msg += " (did you mean '" + std::string(best) + "'?)";
      else {
        msg += " (allowed here:";
        for (auto a : allowed) msg += " " + std::string(a);
        msg += ")";
      }
      keyField.fail(msg);
    }
  }
}

Field Field::at(std::string_view key) const {
  if (!node_.IsMap()) fail("expected a mapping of fields, got " + describe(node_));
  const YAML::Node child = node_[std::string(key)];
  if (!child.IsDefined()) fail("missing required field '" + std::string(key) + "'");
  if (child.IsNull()) Field(file_, child, join(path_, key)).fail("has no value");
  return Field(file_, child, join(path_, key));
}

std::optional<Field> Field::find(std::string_view key) const {
  if (!node_.IsMap()) fail("expected a mapping of fields, got " + describe(node_));
  const YAML::Node child = node_[std::string(key)];
  if (!child.IsDefined()) return std::nullopt;
  if (child.IsNull()) Field(file_, child, join(path_, key)).fail("has no value");
  return Field(file_, child, join(path_, key));
}

std::size_t Field::size() const {
  if (!node_.IsSequence()) fail("expected a list, got " + describe(node_));
  return node_.size();
}

Field Field::operator[](std::size_t i) const {
  if (!node_.IsSequence()) fail("expected a list, got " + describe(node_));
  return Field(file_, node_[i], path_ + "[" + std::to_string(i) + "]");
}

double Field::number() const {
  if (!node_.IsScalar()) fail("expected a number, got " + describe(node_));
  double v;
  if (!YAML::convert<double>::decode(node_, v)) {
    // A number too large (1e999) or too small (1e-999) for a double is not a type error.
    const std::string& s = node_.Scalar();
    char* end = nullptr;
    errno = 0;
    std::strtod(s.c_str(), &end);
    if (!s.empty() && end == s.c_str() + s.size() && errno == ERANGE)
      fail("the number " + s + " is out of the range of a double-precision number");
    fail("expected a number, got " + describe(node_));
  }
  if (std::isnan(v)) fail("must be a finite number, got NaN");
  if (std::isinf(v)) fail(v > 0 ? "must be a finite number, got infinity" : "must be a finite number, got -infinity");
  return v;
}

double Field::positive() const {
  const double v = number();
  if (!(v > 0.0)) fail("must be > 0, got " + node_.Scalar());
  return v;
}

double Field::nonNegative() const {
  const double v = number();
  if (v < 0.0) fail("must be >= 0, got " + node_.Scalar());
  return v;
}

double Field::inRange(double lo, double hi) const {
  const double v = number();
  if (v < lo || v > hi)
    fail("must be between " + formatNumber(lo) + " and " + formatNumber(hi) + ", got " + node_.Scalar());
  return v;
}

double Field::positiveAtMost(double hi) const {
  const double v = number();
  if (!(v > 0.0) || v > hi) fail("must be > 0 and at most " + formatNumber(hi) + ", got " + node_.Scalar());
  return v;
}

long Field::integer() const {
  if (!node_.IsScalar()) fail("expected an integer, got " + describe(node_));
  long v;
  if (!YAML::convert<long>::decode(node_, v)) fail("expected an integer, got " + describe(node_));
  return v;
}

long Field::integerAtLeast(long lo) const {
  const long v = integer();
  if (v < lo) fail("must be >= " + std::to_string(lo) + ", got " + node_.Scalar());
  return v;
}

long Field::integerInRange(long lo, long hi) const {
  const long v = integer();
  if (v < lo || v > hi)
    fail("must be between " + std::to_string(lo) + " and " + std::to_string(hi) + ", got " + node_.Scalar());
  return v;
}

bool Field::boolean() const {
  if (!node_.IsScalar()) fail("expected true or false, got " + describe(node_));
  bool v;
  if (!YAML::convert<bool>::decode(node_, v)) fail("expected true or false, got " + describe(node_));
  return v;
}

std::string Field::text() const {
  if (!node_.IsScalar()) fail("expected a text value, got " + describe(node_));
  return node_.Scalar();
}

std::string Field::oneOf(std::initializer_list<std::string_view> choices) const {
  const std::string v = text();
  for (auto c : choices)
    if (v == c) return v;
  std::string msg = "must be one of";
  bool first = true;
  for (auto c : choices) {
    msg += (first ? " " : ", ") + std::string(c);
    first = false;
  }
  fail(msg + "; got '" + v + "'");
}

std::vector<double> Field::numbers(std::size_t expected_size) const {
  const std::size_t n = size();
  if (expected_size > 0 && n != expected_size)
    fail("expected a list of " + std::to_string(expected_size) + " numbers, got " +
         std::to_string(n));
  if (n == 0) fail("expected a non-empty list of numbers");
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = (*this)[i].number();
  return out;
}

Vector2d Field::vec2() const {
  const auto v = numbers(2);
  return {v[0], v[1]};
}

Vector3d Field::vec3() const {
  const auto v = numbers(3);
  return {v[0], v[1], v[2]};
}

Eigen::MatrixXd Field::matrixColumns(std::size_t cols, std::size_t min_rows, const std::string& what) const {
  const std::size_t n = size();
  if (n < min_rows)
    fail("expected at least " + std::to_string(min_rows) + " " + what + ", got " + std::to_string(n));
  Eigen::MatrixXd M(cols, n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = (*this)[i].numbers(cols);
    for (std::size_t r = 0; r < cols; ++r) M(r, i) = row[r];
  }
  return M;
}

Eigen::MatrixXd Field::matrixColumnsExactly(std::size_t cols, std::size_t rows, const std::string& what) const {
  const std::size_t n = size();
  if (n != rows) fail("expected " + std::to_string(rows) + " " + what + ", got " + std::to_string(n));
  return matrixColumns(cols, rows, what);
}

namespace {
/// Records where each document starts; ignores the content.
struct DocumentStarts : YAML::EventHandler {
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

/// yaml-cpp 0.7 (Debian 12) never returns from YAML::LoadAll when a document starts with a token
/// its parser does not handle there, e.g. a ',' at the start of the file or after a block
/// sequence (jbeder/yaml-cpp#1040, fixed upstream by #1319): every call makes an empty document
/// at the same place and the list grows until memory runs out. Walk the documents first and
/// refuse the input as soon as one starts where the previous one did.
void guardAgainstStuckParser(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentStarts docs;
  while (parser.HandleNextDocument(docs)) {
    const std::size_t n = docs.starts.size();
    if (n >= 2 && docs.starts[n - 1].pos == docs.starts[n - 2].pos) {
      const YAML::Mark& m = docs.starts[n - 1];
      const std::string what = m.pos >= 0 && static_cast<std::size_t>(m.pos) < text.size()
                                   ? std::string("'") + text[static_cast<std::size_t>(m.pos)] + "'"
                                   : std::string("token");
      throw YAML::ParserException(m, "unexpected " + what + " where a value should start");
    }
  }
}
/// Every key and text value must be valid UTF-8 (summary.json, sweep.json and the report are
/// JSON, which holds UTF-8 only; a name with the byte 0xFF would pass the load and fail when the
/// results are written), and the document nests at most kMaxDepth levels. Refuses the first
/// offending node, naming its field.
constexpr int kMaxDepth = 64;
void checkTextAndDepth(const std::string* file, const YAML::Node& node, const std::string& path, int depth) {
  if (depth > kMaxDepth)
    Field(file, node, path.substr(0, path.find('['))).fail("nested " + std::to_string(depth) + " levels deep (lists or mappings inside each other; at most " +
                                 std::to_string(kMaxDepth) + ")");
  if (node.IsScalar()) {
    const std::string& v = node.Scalar();
    if (const std::size_t bad = firstInvalidUtf8(v); bad != std::string::npos) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(v[bad])));
      Field(file, node, path).fail(std::string("not valid UTF-8 text (the byte ") + hex + " at character " +
                                   std::to_string(bad + 1) + "); write names and text in UTF-8");
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      checkTextAndDepth(file, node[i], path + "[" + std::to_string(i) + "]", depth + 1);
  } else if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      const std::string child = path.empty() ? key : path + "." + key;
      checkTextAndDepth(file, kv.first, child, depth + 1);
      checkTextAndDepth(file, kv.second, child, depth + 1);
    }
  }
}

/// The rest of the file (comments) must be UTF-8 too: the scenario's text is kept in sweep.json.
void checkUtf8Text(const std::string* file, const std::string& text) {
  const std::size_t bad = firstInvalidUtf8(text);
  if (bad == std::string::npos) return;
  const auto before = text.begin() + static_cast<std::ptrdiff_t>(bad);
  const int line = 1 + static_cast<int>(std::count(text.begin(), before, '\n'));
  const std::size_t line_start = text.rfind('\n', bad == 0 ? 0 : bad - 1);
  const int column = static_cast<int>(bad - (line_start == std::string::npos || bad == 0 ? 0 : line_start + 1)) + 1;
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(text[bad])));
  throw ScenarioError(*file, line, column, "",
                      std::string("not valid UTF-8 text (the byte ") + hex + "); the file must be UTF-8 throughout");
}
}  // namespace

Field parseDocument(const std::string* file, const std::string& text) {
  // A NUL byte: not a text file (yaml-cpp would report a puzzling syntax error further on).
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(nul), '\n'));
    throw ScenarioError(*file, line, 0, "", "not a text file (a NUL byte on this line)");
  }
  YAML::Node root;
  try {
    guardAgainstStuckParser(text);
    std::vector<YAML::Node> docs = YAML::LoadAll(text);
    if (!docs.empty()) root.reset(docs.front());
    // A second document (after ---) would be ignored silently: refuse it.
    for (std::size_t i = 1; i < docs.size(); ++i)
      if (docs[i].IsDefined() && !docs[i].IsNull())
        Field(file, docs[i], "").fail("the file holds more than one YAML document (separated by ---); a scenario is one document");
  } catch (const YAML::DeepRecursion& e) {  // yaml-cpp's own limit, before ours is checked
    throw ScenarioError(*file, e.mark.line + 1, e.mark.column + 1, "",
                        "YAML nested deeper than the parser allows (lists or mappings inside each other; a "
                        "scenario nests at most " + std::to_string(kMaxDepth) + " levels)");
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(*file, e.mark.line + 1, e.mark.column + 1, "",
                        "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(*file, e.mark.line + 1, e.mark.column + 1, "", "cannot read YAML: " + e.msg);
  }
  checkTextAndDepth(file, root, "", 0);
  checkUtf8Text(file, text);
  Field f(file, root, "");
  if (!root.IsMap()) {
    if (!root.IsDefined() || root.IsNull()) throw ScenarioError(*file, 0, 0, "", "the file is empty");
    f.fail("a scenario must be a mapping of fields at the top level");
  }
  return f;
}

void failAtPath(const Field& root, const std::string& message) {
  const std::size_t colon = message.find(": ");
  if (colon == std::string::npos) root.fail(message);
  const std::string path = message.substr(0, colon);
  const std::string reason = message.substr(colon + 2);
  const std::string full = root.path().empty() ? path : root.path() + "." + path;
  YAML::Node node;
  node.reset(root.node());  // rebind, never assign: YAML::Node::operator= writes through
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node.IsMap()) break;
    const YAML::Node& cnode = node;
    const YAML::Node child = cnode[key];
    if (!child.IsDefined()) break;
    node.reset(child);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  Field(&root.file(), node, full).fail(reason);
}

double numberOr(const Field& parent, std::string_view key, double fallback) {
  const auto f = parent.find(key);
  return f ? f->number() : fallback;
}
double positiveOr(const Field& parent, std::string_view key, double fallback) {
  const auto f = parent.find(key);
  return f ? f->positive() : fallback;
}
double nonNegativeOr(const Field& parent, std::string_view key, double fallback) {
  const auto f = parent.find(key);
  return f ? f->nonNegative() : fallback;
}
long integerOr(const Field& parent, std::string_view key, long fallback, long min_value) {
  const auto f = parent.find(key);
  return f ? f->integerAtLeast(min_value) : fallback;
}
long integerOr(const Field& parent, std::string_view key, long fallback, long min_value, long max_value) {
  const auto f = parent.find(key);
  return f ? f->integerInRange(min_value, max_value) : fallback;
}
bool booleanOr(const Field& parent, std::string_view key, bool fallback) {
  const auto f = parent.find(key);
  return f ? f->boolean() : fallback;
}

}  // namespace vservo::yaml
