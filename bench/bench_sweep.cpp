// Sweep throughput of the I4R paper task (docs/performance.md, "Sweeps").
//
//   BM_SweepI4rPaperRun     one run of `vservo sweep scenarios/i4r_paper_noise02.yaml` (both rods,
//                           camera-frame error, 0.2 deg edge noise, camera at 100 Hz, the kinematic
//                           I4R at 1 kHz with its forward kinematics every cycle), shortened to
//                           10 s simulated (stop.max_time_s 15 -> 10), on one thread: the CPU cost
//                           of one run, the whole per-run path of the sweep (perturbation, task
//                           setup, the 10 000 cycles, metrics). runs/s is per core.
//   BM_SweepI4rPaperThreads the same runs through sweep::execute on 2 threads (runs/s on the
//                           wall clock of this machine: meaningful only on a quiet machine).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "vservo/experiments/sweep.hpp"
#include "vservo/io/sweep_files.hpp"

using namespace vservo;

namespace {

sweep::Sweep paperSweep(long runs) {
  const std::filesystem::path file = std::filesystem::path(VSERVO_SOURCE_DIR) / "scenarios" / "i4r_paper_noise02.yaml";
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string from = "max_time_s: 15", to = "max_time_s: 10";
  const auto at = yaml.find(from);
  if (at == std::string::npos) throw std::runtime_error("bench_sweep: no 'max_time_s: 15' in " + file.string());
  yaml.replace(at, from.size(), to);
  sweep::SweepSpec spec;
  spec.scenario_file_name = "i4r_paper_noise02_10s.yaml";
  spec.scenario_text = yaml;
  spec.runs = runs;
  return sweep::makeSweep(spec);
}

void BM_SweepI4rPaperRun(benchmark::State& state) {
  const sweep::Sweep sw = paperSweep(1000000);
  long index = 0, converged = 0;
  for (auto _ : state) {
    const sweep::RunRecord r = sw.run(index++);
    converged += r.converged ? 1 : 0;
    benchmark::DoNotOptimize(r.metrics.data());
  }
  if (converged != index) state.SkipWithError("a run of the paper task did not converge");
  state.SetItemsProcessed(index);
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(index), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SweepI4rPaperRun)->Unit(benchmark::kMillisecond);

void BM_SweepI4rPaperThreads(benchmark::State& state) {
  const long runs = 40;
  const sweep::Sweep sw = paperSweep(runs);
  sweep::ExecuteOptions opt;
  opt.threads = static_cast<int>(state.range(0));
  long total = 0;
  for (auto _ : state) {
    const sweep::ExecuteResult res = sweep::execute(sw, opt);
    total += static_cast<long>(res.records.size());
  }
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SweepI4rPaperThreads)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
