// vservo report DIR: one self-contained HTML file (report.html) from the result folders in DIR.
//
// The page is the JavaScript bundle built from report/ (three.js, uPlot and the report's own
// code, bundled by esbuild at build time, see docs/report.md) with the data of every run inlined:
// summary.json verbatim, trajectory.csv thinned to at most kMaxRows rows (numbers to 7 significant
// digits) and the run's PNG figures as data URIs. Nothing refers to another file or server.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "report_sweep.hpp"
#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/version.hpp"
#include "vservo/core/format.hpp"

namespace vservo::app {

namespace {
namespace fs = std::filesystem;

constexpr std::size_t kMaxRows = 1000;  ///< rows kept per trajectory (the last row always)

/// Bad input: the message is printed, the exit status is kBadInput.
struct ReportInputError {
  std::string message;
};

std::string readFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw ReportInputError{"cannot read '" + p.string() + "'"};
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

/// One CSV row with every number rewritten to 7 significant digits (text fields kept).
std::string compactRow(const std::string& row) {
  std::string out;
  out.reserve(row.size());
  std::size_t start = 0;
  while (true) {
    std::size_t end = row.find(',', start);
    const std::string field = row.substr(start, end == std::string::npos ? std::string::npos : end - start);
    char* stop = nullptr;
    errno = 0;
    const double v = std::strtod(field.c_str(), &stop);
    if (!field.empty() && stop == field.c_str() + field.size() && std::isfinite(v)) {
      out += formatNumber(v, 7);
    } else {
      out += field;
    }
    if (end == std::string::npos) break;
    out += ',';
    start = end + 1;
  }
  return out;
}

/// Rows per value of the `stage` column (the arm runs' stages), counted over the whole
/// trajectory: {"1": rows, ...}; empty when there is no such column.
nlohmann::json stageRows(const std::vector<std::string>& lines) {
  nlohmann::json counts = nlohmann::json::object();
  std::size_t col = 0, start = 0;
  const std::string& header = lines.front();
  bool found = false;
  for (std::size_t end = 0; end != std::string::npos; start = end + 1, ++col) {
    end = header.find(',', start);
    if (header.compare(start, end == std::string::npos ? std::string::npos : end - start, "stage") == 0) {
      found = true;
      break;
    }
  }
  if (!found) return counts;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::size_t b = 0;
    for (std::size_t k = 0; k < col && b != std::string::npos; ++k) {
      b = lines[i].find(',', b);
      if (b != std::string::npos) ++b;
    }
    if (b == std::string::npos) continue;
    const std::string v = lines[i].substr(b, lines[i].find(',', b) - b);
    counts[v] = counts.value(v, 0L) + 1;
  }
  return counts;
}

/// trajectory.csv thinned to at most kMaxRows rows: every k-th row and the last one.
std::string thinTrajectory(const fs::path& csv, std::size_t& rows_total, nlohmann::json& stage_rows) {
  const std::vector<std::string> lines = splitLines(readFile(csv));
  if (lines.empty()) throw ReportInputError{csv.string() + ": empty file (no header row)"};
  const std::string& header = lines.front();
  if (header.rfind("time_s,", 0) != 0 && header != "time_s")
    throw ReportInputError{csv.string() + ": the header does not start with time_s (not a vservo trajectory)"};
  rows_total = lines.size() - 1;
  stage_rows = stageRows(lines);
  std::string out = header + "\n";
  if (rows_total == 0) return out;
  const std::size_t stride = (rows_total + kMaxRows - 1) / kMaxRows;
  for (std::size_t i = 1; i < lines.size(); i += stride) out += compactRow(lines[i]) + "\n";
  if ((rows_total - 1) % stride != 0) out += compactRow(lines.back()) + "\n";
  return out;
}

std::string base64(const std::string& in) {
  static constexpr char tbl[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += tbl[(v >> 18) & 63], out += tbl[(v >> 12) & 63], out += tbl[(v >> 6) & 63], out += tbl[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += tbl[(v >> 18) & 63], out += tbl[(v >> 12) & 63];
    out += i + 1 < in.size() ? tbl[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

/// What a report shows: run folders (summary.json) and sweep folders (sweep.json), with their
/// names in the report.
struct Found {
  std::vector<std::pair<fs::path, std::string>> runs, sweeps;
};

/// The run folders of `dir` named `prefix` + their folder name (its sub-folders holding a summary.json).
void addRuns(const fs::path& dir, const std::string& prefix, Found& f) {
  std::error_code ec, list_ec;
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(dir, list_ec))
    if (e.is_directory(ec) && fs::is_regular_file(e.path() / "summary.json", ec)) runs.push_back(e.path());
  if (list_ec) throw ReportInputError{"cannot list '" + dir.string() + "': " + list_ec.message()};
  std::sort(runs.begin(), runs.end());
  for (const fs::path& r : runs) f.runs.emplace_back(r, prefix + r.filename().string());
}

/// dir itself when it is a run folder; a sweep folder (sweep.json) with the runs replayed into
/// it; else its sub-folders that are run or sweep folders (and the runs replayed into those).
Found findResults(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw ReportInputError{"'" + dir.string() + "' does not exist"};
  if (!fs::is_directory(dir, ec)) throw ReportInputError{"'" + dir.string() + "' is not a folder"};
  Found f;
  if (fs::is_regular_file(dir / "summary.json", ec)) {
    f.runs.emplace_back(dir, dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string());
    return f;
  }
  if (isSweepFolder(dir)) {
    const fs::path abs = fs::absolute(dir).lexically_normal();
    f.sweeps.emplace_back(dir, (abs.filename().empty() ? abs.parent_path() : abs).filename().string());
    addRuns(dir, "", f);
    return f;
  }
  addRuns(dir, "", f);
  std::vector<fs::path> sweeps;
  std::error_code list_ec;
  for (const auto& e : fs::directory_iterator(dir, list_ec))
    if (e.is_directory(ec) && isSweepFolder(e.path()) && !fs::is_regular_file(e.path() / "summary.json", ec))
      sweeps.push_back(e.path());
  std::sort(sweeps.begin(), sweeps.end());
  for (const fs::path& sw : sweeps) {
    f.sweeps.emplace_back(sw, sw.filename().string());
    addRuns(sw, sw.filename().string() + "/", f);
  }
  if (f.runs.empty() && f.sweeps.empty())
    throw ReportInputError{"no results in '" + dir.string() +
                           "': no <run>/summary.json and no <sweep>/sweep.json in it (write some with `vservo run "
                           "SCENARIO --out " +
                           (dir / "NAME").string() + "`, `vservo sweep SCENARIO ... --out " + (dir / "NAME").string() +
                           "` or scripts/run-all.sh)"};
  return f;
}

nlohmann::json loadRun(const fs::path& run, const std::string& name) {
  const fs::path summary_path = run / "summary.json";
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(readFile(summary_path));
  } catch (const nlohmann::json::parse_error& e) {
    throw ReportInputError{summary_path.string() + ": malformed JSON: " + e.what()};
  }
  if (!summary.is_object()) throw ReportInputError{summary_path.string() + ": not a JSON object"};
  if (!summary.contains("kind") || !summary["kind"].is_string())
    throw ReportInputError{summary_path.string() + ": kind: missing or not a string"};
  if (!summary.contains("status") || !summary["status"].is_string())
    throw ReportInputError{summary_path.string() + ": status: missing or not a string"};
  const fs::path csv = run / "trajectory.csv";
  std::error_code ec;
  if (!fs::is_regular_file(csv, ec)) throw ReportInputError{run.string() + ": no trajectory.csv next to summary.json"};
  std::size_t rows_total = 0;
  nlohmann::json r, stage_rows;
  r["name"] = name;
  r["summary"] = std::move(summary);
  r["csv"] = thinTrajectory(csv, rows_total, stage_rows);
  r["rows_total"] = rows_total;
  if (!stage_rows.empty()) r["stage_rows"] = stage_rows;  // the arm runs' rows per stage, unthinned
  std::vector<fs::path> pngs;
  for (const auto& e : fs::directory_iterator(run, ec))
    if (e.is_regular_file(ec) && e.path().extension() == ".png") pngs.push_back(e.path());
  std::sort(pngs.begin(), pngs.end());
  r["figures"] = nlohmann::json::array();
  for (const fs::path& p : pngs)
    r["figures"].push_back({{"name", p.filename().string()}, {"src", "data:image/png;base64," + base64(readFile(p))}});
  return r;
}

/// The folder holding the built bundle (vservo-report.js, vservo-report.css).
fs::path findAssets() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("VSERVO_REPORT_ASSETS"); env && *env) candidates.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::canonical("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "vservo" / "report");
#ifdef VSERVO_REPORT_ASSETS_BUILD_DIR
  candidates.emplace_back(VSERVO_REPORT_ASSETS_BUILD_DIR);
#endif
  for (const fs::path& c : candidates)
    if (fs::is_regular_file(c / "vservo-report.js", ec) && fs::is_regular_file(c / "vservo-report.css", ec)) return c;
  return {};
}

/// Text inside <script>: "</script" and "<!--" must not appear literally (the HTML parser would
/// end or escape the element). Both only occur inside strings here, where "<\/" means "</".
std::string scriptSafe(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 64);
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size()) {
      const char next = text[i + 1];
      if (next == '/') {
        std::string tag = text.substr(i + 2, 6);
        std::transform(tag.begin(), tag.end(), tag.begin(), [](unsigned char c) { return std::tolower(c); });
        if (tag == "script") {
          out += "<\\/";
          ++i;
          continue;
        }
      } else if (next == '!' && text.compare(i, 4, "<!--") == 0) {
        out += "\\u003c!--";
        i += 3;
        continue;
      }
    }
    out += text[i];
  }
  return out;
}

std::string htmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}
}  // namespace

int reportCommand(const ReportArgs& args) {
  nlohmann::json data;
  fs::path out;
  try {
    const Found found = findResults(args.dir);
    out = args.out.empty() ? args.dir / "report.html" : args.out;
    std::error_code ec;
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec)) throw ReportInputError{"--out: '" + parent.string() + "' is not a folder"};
    if (fs::is_directory(out, ec)) throw ReportInputError{"--out: '" + out.string() + "' is a folder"};
    data["vservo_version"] = std::string(kVersion);
    data["source"] = fs::absolute(args.dir).lexically_normal().string();
    data["runs"] = nlohmann::json::array();
    for (const auto& [dir, name] : found.runs) data["runs"].push_back(loadRun(dir, name));
    data["sweeps"] = nlohmann::json::array();
    for (const auto& [dir, name] : found.sweeps) {
      try {
        data["sweeps"].push_back(loadSweep(dir, name));
      } catch (const InvalidArgument& e) {
        throw ReportInputError{e.what()};
      }
    }
  } catch (const ReportInputError& e) {
    std::cerr << "vservo report: " << e.message << "\n";
    return kBadInput;
  }

  const fs::path assets = findAssets();
  if (assets.empty()) {
    std::cerr << "vservo report: the report's JavaScript bundle is not built (vservo-report.js): build "
                 "vservo with Node.js and npm installed (scripts/install-deps.sh, scripts/build.sh), or "
                 "point VSERVO_REPORT_ASSETS at the folder holding it\n";
    return kInternalError;
  }
  std::string js, css;
  try {
    js = readFile(assets / "vservo-report.js");
    css = readFile(assets / "vservo-report.css");
  } catch (const ReportInputError& e) {
    std::cerr << "vservo report: " << e.message << "\n";
    return kInternalError;
  }

  const std::string title = "vservo report: " + htmlEscape(fs::absolute(args.dir).lexically_normal().string());
  std::string html;
  html.reserve(js.size() + css.size() + 4096);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<meta name=\"generator\" content=\"vservo " + std::string(kVersion) + "\">\n";
  html += "<title>" + title + "</title>\n<style>\n" + css + "\n</style>\n</head>\n<body>\n";
  html += "<noscript>This report needs JavaScript.</noscript>\n<div id=\"app\"></div>\n";
  html += "<script id=\"vservo-data\" type=\"application/json\">" + scriptSafe(data.dump()) + "</script>\n";
  html += "<script>\n" + scriptSafe(js) + "\n</script>\n</body>\n</html>\n";
  try {
    writeFileAtomically(out, html);
  } catch (const std::exception& e) {
    std::cerr << "vservo report: --out: " << e.what() << "\n";
    return kBadInput;
  }
  if (!args.quiet)
    std::cout << "vservo report: " << data["runs"].size() << " runs"
              << (data["sweeps"].empty() ? std::string() : ", " + std::to_string(data["sweeps"].size()) + " sweeps")
              << " -> " << out.string() << " (" << (html.size() + 512) / 1024 << " KiB)\n";
  return 0;
}

}  // namespace vservo::app
