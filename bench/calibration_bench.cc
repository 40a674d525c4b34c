// The calibration's accuracy bar (issue #6): calibrate on the default scene and on five
// more seeded scenes with other camera poses, the true servo maps perturbed by up to ±8% in
// gain and ±8° in offset from nominal, once without deadband and backlash and once with
// 4 µs and 0.3° on every servo; evaluate each against the simulator's truth
// (tofarm/studies/simulated_calibration.h) and print every figure with its ratio to its bar.
//
//   calibration_bench [--quick]   (--quick: the default scene only)

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "tofarm/studies/bench_scenes.h"
#include "tofarm/studies/simulated_calibration.h"
#include "tofarm/common/units.h"

namespace {

using namespace tofarm;

using Variant = studies::NamedScene;

struct Row {
  std::string scene;
  bool accepted = false;
  std::string refusal;
  calib::CalibrationErrors errors;
  double validation_rms_mm = 0;
  double wall_s = 0;
};

Row Run(const Variant& variant, bool ideal_servos) {
  sim::Scene scene = variant.scene;
  studies::SetServoPlay(scene, ideal_servos ? 0.0 : 4.0, ideal_servos ? 0.0 : 0.3);
  Row row;
  row.scene = variant.name;
  const auto start = std::chrono::steady_clock::now();
  sim::Simulation simulation(scene);
  const calib::CalibrationRun run = studies::CalibrateInSimulation(simulation, arm::Al5dPreset());
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  row.accepted = run.estimate.accepted;
  if (!row.accepted) row.refusal = run.estimate.refusals.front();
  row.validation_rms_mm = run.estimate.calibration.validation_rms_mm;
  row.errors = studies::EvaluateInSimulation(simulation, run.estimate.calibration, 100, 7);
  return row;
}

void PrintTable(const char* title, const std::vector<Row>& rows, double bar_rms, double bar_max,
                bool check_maps) {
  std::printf("\n%s\n", title);
  std::printf("%-26s %-8s %9s %9s %10s %11s %9s %8s\n", "scene", "result", "TCP rms", "TCP max",
              "gain err", "offset err", "base err", "wall");
  std::printf("%-26s %-8s %9s %9s %10s %11s %9s %8s\n", "", "", "mm", "mm", "% worst", "deg worst",
              "mm", "s");
  double worst_rms = 0, worst_max = 0, worst_gain = 0, worst_offset = 0, worst_wall = 0;
  for (const Row& r : rows) {
    std::printf("%-26s %-8s %9.3f %9.3f %10.3f %11.3f %9.3f %8.2f\n", r.scene.c_str(),
                r.accepted ? "accepted" : "REFUSED", r.errors.tcp_rms_mm, r.errors.tcp_max_mm,
                r.errors.worst_gain_error_percent(), r.errors.worst_offset_error_deg(),
                r.errors.base_point_error_mm, r.wall_s);
    std::printf("    per joint (base, shoulder, elbow, wrist): gain %% [%+.3f %+.3f %+.3f %+.3f]  offset deg [%+.3f %+.3f %+.3f %+.3f]  validation rms %.3f mm\n",
                r.errors.gain_error_percent[0], r.errors.gain_error_percent[1], r.errors.gain_error_percent[2],
                r.errors.gain_error_percent[3], r.errors.offset_error_deg[0], r.errors.offset_error_deg[1],
                r.errors.offset_error_deg[2], r.errors.offset_error_deg[3], r.validation_rms_mm);
    if (!r.accepted) std::printf("    refused: %s\n", r.refusal.c_str());
    worst_rms = std::max(worst_rms, r.errors.tcp_rms_mm);
    worst_max = std::max(worst_max, r.errors.tcp_max_mm);
    worst_gain = std::max(worst_gain, r.errors.worst_gain_error_percent());
    worst_offset = std::max(worst_offset, r.errors.worst_offset_error_deg());
    worst_wall = std::max(worst_wall, r.wall_s);
  }
  std::printf("worst / bar:  TCP rms %.3f / %.1f mm = %.2f", worst_rms, bar_rms, worst_rms / bar_rms);
  if (bar_max > 0) std::printf(",  TCP max %.3f / %.1f mm = %.2f", worst_max, bar_max, worst_max / bar_max);
  if (check_maps) {
    std::printf(",  gain %.3f / 0.5 %% = %.2f,  offset %.3f / 0.3 deg = %.2f", worst_gain,
                worst_gain / 0.5, worst_offset, worst_offset / 0.3);
  }
  std::printf(",  wall %.2f / 30 s = %.2f\n", worst_wall, worst_wall / 30.0);
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::vector<Variant> scenes = studies::BenchScenes();
  if (quick) scenes.resize(1);
  std::vector<Row> ideal, real;
  for (const Variant& v : scenes) {
    ideal.push_back(Run(v, true));
    std::fprintf(stderr, "%s (ideal servos): %.1f s\n", v.name.c_str(), ideal.back().wall_s);
  }
  for (const Variant& v : scenes) {
    real.push_back(Run(v, false));
    std::fprintf(stderr, "%s (deadband, backlash): %.1f s\n", v.name.c_str(), real.back().wall_s);
  }
  std::printf("calibration accuracy bar: gains perturbed up to +-8%%, offsets up to +-8 deg; "
              "TCP error over 100 random reachable poses per scene (seed 7)\n");
  PrintTable("servos without deadband or backlash (bars: TCP 1.5 mm rms, 4 mm max, gain 0.5 %, offset 0.3 deg)",
             ideal, 1.5, 4.0, true);
  PrintTable("deadband 4 us and backlash 0.3 deg on every servo (bar: TCP 3 mm rms)", real, 3.0, 0, false);
  bool all = true;
  for (const auto* rows : {&ideal, &real}) {
    for (const Row& r : *rows) all = all && r.accepted;
  }
  return all ? 0 : 1;
}
