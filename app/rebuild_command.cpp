// vservo rebuild-planning-tests: writes the four Table II tests of Keshmiri & Xie as scenario
// files (src/io/planning_tests.cpp does the work; docs/planning.md explains the rebuild).
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/experiments/planning_tests.hpp"

namespace vservo::app {

int rebuildPlanningTestsCommand(const RebuildArgs& args) {
  namespace fs = std::filesystem;
  RebuildOptions o;
  if (!args.principal_point.empty()) {
    if (args.principal_point.size() != 2) {
      std::cerr << "vservo: --principal-point: expected two numbers U V (pixels)\n";
      return kBadInput;
    }
    o.u0_px = args.principal_point[0];
    o.v0_px = args.principal_point[1];
  }
  o.name_suffix = args.suffix;
  std::vector<RebuiltTest> tests;
  try {
    tests = rebuildPlanningTests(o);
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo: " << e.what() << "\n";
    return kNotConverged;
  }
  std::error_code ec;
  if (fs::exists(args.out, ec) && !fs::is_directory(args.out, ec)) {
    std::cerr << "vservo: --out: '" << args.out.string() << "' is not a folder\n";
    return kBadInput;
  }
  int differ = 0;
  for (const RebuiltTest& t : tests) {
    for (const auto& [file, text] : t.files()) {
      const fs::path path = args.out / file;
      if (args.check) {
        std::ifstream in(path, std::ios::binary);
        std::stringstream ss;
        ss << in.rdbuf();
        if (!in || ss.str() != text) {
          std::cerr << "vservo: " << path.string() << " differs from the rebuild\n";
          ++differ;
        }
        continue;
      }
      fs::create_directories(args.out, ec);
      try {
        writeFileAtomically(path, text);
      } catch (const std::exception& e) {
        std::cerr << "vservo: --out: " << e.what() << "\n";
        return kBadInput;
      }
      if (!args.quiet) std::cout << "wrote " << path.string() << "\n";
    }
    if (!args.quiet)
      std::cout << "  Test " << t.number << ": square " << t.side_m << " m, PnP residuals " << t.initial_rms_px
                << " / " << t.desired_rms_px << " px, placement margin " << t.min_margin_deg << " deg, t_f "
                << t.t_f_s << " s, b " << t.baseline_m << " m\n";
  }
  if (args.check && !args.quiet && differ == 0) std::cout << "every file matches the rebuild\n";
  return differ == 0 ? kConverged : kNotConverged;
}

}  // namespace vservo::app
