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
#include "vservo/core/files.hpp"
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

// Named limits of what the report reads, checked before anything is read or allocated.
constexpr std::uintmax_t kMaxSummaryBytes = 16u << 20;   ///< summary.json (shipped ones: < 1 MiB)
constexpr std::uintmax_t kMaxFigureBytes = 32u << 20;    ///< each PNG figure inlined
constexpr std::uintmax_t kMaxAssetBytes = 64u << 20;     ///< the report's own bundle
/// trajectory.csv is streamed (only the kept rows are held), but a row longer than this is not
/// a vservo trajectory (a 1000-point run's rows are about 60 KB).
constexpr std::size_t kMaxRowBytes = 256u << 10;
/// Largest trajectory.csv read: 2000000 rows of a 1000-point run would be about 120 GB; the
/// loader refuses runs of more than 1e8 values (about 1.5 GB).
constexpr std::uintmax_t kMaxTrajectoryBytes = 4ull << 30;

std::string mib(std::uintmax_t bytes) { return formatNumber(static_cast<double>(bytes) / (1024.0 * 1024.0), 4) + " MiB"; }

/// The whole file, refused before reading when it is not a regular file or larger than `max_bytes`.
std::string readFile(const fs::path& p, std::uintmax_t max_bytes) {
  if (const std::string why = whyNotARegularFile(p); !why.empty()) throw ReportInputError{p.string() + ": " + why};
  std::error_code ec;
  const std::uintmax_t bytes = fs::file_size(p, ec);
  if (!ec && bytes > max_bytes)
    throw ReportInputError{p.string() + ": too large for the report (" + mib(bytes) + ", at most " + mib(max_bytes) +
                           "); not read"};
  std::ifstream f(p, std::ios::binary);
  if (!f) throw ReportInputError{"cannot read '" + p.string() + "'"};
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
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

/// The index of column `name` in a CSV header, or npos.
std::size_t columnIndex(const std::string& header, const std::string& name) {
  std::size_t col = 0, start = 0;
  for (std::size_t end = 0; end != std::string::npos; start = end + 1, ++col) {
    end = header.find(',', start);
    if (header.compare(start, end == std::string::npos ? std::string::npos : end - start, name) == 0) return col;
  }
  return std::string::npos;
}

/// Field `col` of a CSV row into `v`; false when the row is shorter.
bool fieldAt(const std::string& row, std::size_t col, std::string& v) {
  std::size_t b = 0;
  for (std::size_t k = 0; k < col && b != std::string::npos; ++k) {
    b = row.find(',', b);
    if (b != std::string::npos) ++b;
  }
  if (b == std::string::npos) return false;
  v = row.substr(b, row.find(',', b) - b);
  return true;
}

/// trajectory.csv thinned to at most kMaxRows rows: every k-th row and the last one. Streamed
/// twice (count, then keep), so that memory holds the kept rows only, whatever the file's size;
/// `stage_rows`: rows per value of the `stage` column (the arm runs' stages) over every row.
std::string thinTrajectory(const fs::path& csv, std::size_t& rows_total, nlohmann::json& stage_rows) {
  if (const std::string why = whyNotARegularFile(csv); !why.empty()) throw ReportInputError{csv.string() + ": " + why};
  std::error_code ec;
  if (const std::uintmax_t bytes = fs::file_size(csv, ec); !ec && bytes > kMaxTrajectoryBytes)
    throw ReportInputError{csv.string() + ": too large for the report (" + mib(bytes) + ", at most " +
                           mib(kMaxTrajectoryBytes) + "); not read"};
  auto open = [&] {
    std::ifstream f(csv, std::ios::binary);
    if (!f) throw ReportInputError{"cannot read '" + csv.string() + "'"};
    return f;
  };
  // Reads the next non-empty line into `line` (without its \r\n), refusing one longer than kMaxRowBytes.
  std::size_t line_no = 0;
  auto next = [&](std::istream& in, std::string& line) {
    while (true) {
      line.clear();
      char c;
      while (in.get(c) && c != '\n') {
        if (line.size() >= kMaxRowBytes)
          throw ReportInputError{csv.string() + ":" + std::to_string(line_no + 1) + ": a row longer than " +
                                 mib(kMaxRowBytes) + " (not a vservo trajectory)"};
        line += c;
      }
      if (line.empty() && !in) return false;
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!line.empty()) return true;
      if (!in) return false;
    }
  };
  std::string header, line;
  std::ifstream in = open();
  if (!next(in, header)) throw ReportInputError{csv.string() + ": empty file (no header row)"};
  if (header.rfind("time_s,", 0) != 0 && header != "time_s")
    throw ReportInputError{csv.string() + ": the header does not start with time_s (not a vservo trajectory)"};
  const std::size_t stage_col = columnIndex(header, "stage");
  stage_rows = nlohmann::json::object();
  rows_total = 0;
  while (next(in, line)) {
    ++rows_total;
    std::string v;
    if (stage_col != std::string::npos && fieldAt(line, stage_col, v)) stage_rows[v] = stage_rows.value(v, 0L) + 1;
  }
  std::string out = header + "\n";
  if (rows_total == 0) return out;
  const std::size_t stride = (rows_total + kMaxRows - 1) / kMaxRows;
  std::ifstream again = open();
  line_no = 0;
  next(again, line);  // the header
  for (std::size_t i = 0; i < rows_total && next(again, line); ++i)
    if (i % stride == 0 || i + 1 == rows_total) out += compactRow(line) + "\n";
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
    summary = nlohmann::json::parse(readFile(summary_path, kMaxSummaryBytes));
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
    r["figures"].push_back({{"name", p.filename().string()}, {"src", "data:image/png;base64," + base64(readFile(p, kMaxFigureBytes))}});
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
    js = readFile(assets / "vservo-report.js", kMaxAssetBytes);
    css = readFile(assets / "vservo-report.css", kMaxAssetBytes);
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
  html += "<script id=\"vservo-data\" type=\"application/json\">" + scriptSafe(data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)) + "</script>\n";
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
