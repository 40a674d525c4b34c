#pragma once
// The console table, and per benchmark the best repetition's CPU and wall time per
// iteration (the least disturbed by other work on the machine and by this virtual machine's
// slow phases); with --benchmark_report_aggregates_only, which reports no single
// repetitions, the median aggregate instead. Shared by the benchmark programs' summaries.

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace tofarm::bench {

class BestRunReporter : public benchmark::ConsoleReporter {
 public:
  struct Times {
    double cpu_ns = NAN, real_ns = NAN;  ///< NaN when the benchmark did not run
    bool from_iterations = false;        ///< false: the median aggregate
  };

  explicit BestRunReporter(OutputOptions options = OO_Defaults) : ConsoleReporter(options) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const double to_ns = benchmark::GetTimeUnitMultiplier(benchmark::kNanosecond) /
                           benchmark::GetTimeUnitMultiplier(r.time_unit);
      const bool iteration = r.run_type == Run::RT_Iteration && r.iterations > 0;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (!iteration && !median) continue;
      Times& t = times_[r.run_name.function_name];
      if (iteration) {
        const double cpu = r.GetAdjustedCPUTime() * to_ns, real = r.GetAdjustedRealTime() * to_ns;
        t.cpu_ns = t.from_iterations ? std::fmin(t.cpu_ns, cpu) : cpu;
        t.real_ns = t.from_iterations ? std::fmin(t.real_ns, real) : real;
        t.from_iterations = true;
      } else if (!t.from_iterations) {
        t.cpu_ns = r.GetAdjustedCPUTime() * to_ns;
        t.real_ns = r.GetAdjustedRealTime() * to_ns;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }

  /// The times of benchmark `name` (its function name, e.g. "BM_Demodulate").
  Times times(const std::string& name) const {
    const auto it = times_.find(name);
    return it == times_.end() ? Times{} : it->second;
  }
  /// Every benchmark that ran, by name.
  const std::map<std::string, Times>& all() const { return times_; }

 private:
  std::map<std::string, Times> times_;
};

}  // namespace tofarm::bench
