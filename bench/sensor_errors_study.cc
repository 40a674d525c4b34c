// Issue #19, part 3: does the calibration survive the SR4000's systematic range errors?
// Calibrates (ideal servos, as calibration_bench's first table) on the default, oblique-45°
// and 1.3 m bench scenes with the camera's `systematic_errors` and `realism` profiles off and
// on, and evaluates each calibration against the simulator's truth (100 random reachable
// poses, seed 7): TCP error RMS / max, the calibration's own validation RMS, and the ratio of
// the TCP RMS to the 1.5 mm bar.
//
//   sensor_errors_study [--scene NAME]... [--variant V]...
//   V: none, errors, realism, both (the default four), or one error of the sr4000 profile
//   alone: cyclic, amplitude, scattering, warm-up. Default scenes: default, oblique 45deg,
//   at 1.3 m.

#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "tofarm/studies/bench_scenes.h"
#include "tofarm/studies/simulated_calibration.h"

namespace {

using namespace tofarm;

struct Variant {
  std::string name;
  std::function<void(sim::SensorConfig&)> apply;
};

// The variant that sets one field of the `systematic_errors: sr4000` profile, the rest off.
Variant OneError(const std::string& name, double sim::SensorConfig::*field) {
  return {name, [field](sim::SensorConfig& s) {
            sim::SensorConfig all;
            sim::ApplySystematicErrorsProfile("sr4000", all);
            s.*field = all.*field;
          }};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> only_scenes, only_variants;
  for (int a = 1; a + 1 < argc; ++a) {
    if (!std::strcmp(argv[a], "--scene")) only_scenes.push_back(argv[++a]);
    else if (!std::strcmp(argv[a], "--variant")) only_variants.push_back(argv[++a]);
  }
  // Without --variant: the profiles (none, errors, realism, both), not the single errors.
  if (only_variants.empty()) only_variants = {"none", "errors", "realism", "both"};
  const std::vector<Variant> variants = {
      {"none", [](sim::SensorConfig&) {}},
      {"errors", [](sim::SensorConfig& s) { sim::ApplySystematicErrorsProfile("sr4000", s); }},
      {"realism", [](sim::SensorConfig& s) { sim::ApplyRealismProfile("sr4000", s); }},
      {"both", [](sim::SensorConfig& s) {
         sim::ApplySystematicErrorsProfile("sr4000", s);
         sim::ApplyRealismProfile("sr4000", s);
       }},
      // Each error of the sr4000 profile alone (run with --variant NAME).
      OneError("cyclic", &sim::SensorConfig::cyclic_amplitude_mm),
      OneError("amplitude", &sim::SensorConfig::amplitude_offset_mm_per_decade),
      OneError("scattering", &sim::SensorConfig::scattering_fraction),
      OneError("warm-up", &sim::SensorConfig::warm_up_drift_mm),
  };
  auto wanted = [](const std::vector<std::string>& only, const std::string& name) {
    if (only.empty()) return true;
    for (const auto& o : only) {
      if (o == name) return true;
    }
    return false;
  };
  std::printf("calibration with the sensor's error profiles, ideal servos, 100 poses (seed 7)\n");
  std::printf("%-16s %-8s %-8s %9s %9s %11s %9s %7s\n", "scene", "variant", "result", "TCP rms",
              "TCP max", "validation", "rms/1.5", "wall s");
  int failures = 0;
  for (const studies::NamedScene& named : studies::BenchScenes()) {
    if (only_scenes.empty() ? !(named.name == "default" || named.name == "oblique 45deg" ||
                                named.name == "at 1.3 m")
                            : !wanted(only_scenes, named.name)) {
      continue;
    }
    for (const Variant& v : variants) {
      if (!wanted(only_variants, v.name)) continue;
      sim::Scene scene = named.scene;
      studies::SetServoPlay(scene, 0.0, 0.0);
      v.apply(scene.camera.sensor);
      const auto start = std::chrono::steady_clock::now();
      sim::Simulation simulation(scene);
      const calib::CalibrationRun run =
          studies::CalibrateInSimulation(simulation, arm::Al5dPreset());
      const calib::CalibrationErrors e =
          studies::EvaluateInSimulation(simulation, run.estimate.calibration, 100, 7);
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("%-16s %-8s %-8s %9.3f %9.3f %11.3f %9.2f %7.1f\n", named.name.c_str(),
                  v.name.c_str(), run.estimate.accepted ? "accepted" : "REFUSED", e.tcp_rms_mm,
                  e.tcp_max_mm, run.estimate.calibration.validation_rms_mm, e.tcp_rms_mm / 1.5,
                  wall);
      if (!run.estimate.accepted) {
        std::printf("    refused: %s\n", run.estimate.refusals.front().c_str());
      }
      std::fflush(stdout);
      if (!run.estimate.accepted || e.tcp_rms_mm > 1.5) ++failures;
    }
  }
  return failures == 0 ? 0 : 1;
}
