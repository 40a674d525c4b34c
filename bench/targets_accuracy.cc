// Accuracy of the target positions against the simulator's truth on the default scene (the
// paper's set-up), with 50-frame averages, over a set of arm poses; and the saturation
// study on the same frames: 1–3 of each disc's brightest pixels replaced by saturated (NaN)
// pixels, the robust estimator's error beside plain Eq. 6's.
//
// Prints, per target, the median and largest error over the poses for the plane-area
// estimator and the paper's Eq. 6, their ratio, and the pass/fail of the 0.3 mm bar.
//
// Usage: targets_accuracy [--average N] [--poses N]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/targets/target_finder.h"

namespace {

using tofarm::common::Vector3;
namespace targets = tofarm::targets;
namespace sim = tofarm::sim;
namespace tof = tofarm::tof;

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double Max(const std::vector<double>& v) { return v.empty() ? NAN : *std::max_element(v.begin(), v.end()); }

targets::TargetFinderConfig Config(const sim::Scene& scene, targets::CentroidMethod method) {
  targets::TargetFinderConfig cfg;
  cfg.centroid.method = method;
  const auto& g = scene.arm.model.geometry;
  cfg.identification.separations.shoulder_elbow = g.shoulder_elbow;
  cfg.identification.separations.elbow_wrist = g.elbow_wrist;
  cfg.identification.separations.wrist_tool = g.tool_target;
  return cfg;
}

}  // namespace

int main(int argc, char** argv) {
  int average = 50, pose_count = 12;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--average") && a + 1 < argc) average = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--poses") && a + 1 < argc) pose_count = std::atoi(argv[++a]);
  }
  const std::vector<std::string> names = {"shoulder", "elbow", "wrist", "tool"};
  const std::vector<targets::CentroidMethod> methods = {targets::CentroidMethod::kPlaneArea,
                                                        targets::CentroidMethod::kEq6};
  // errors[method][target] over poses; saturation[method][nan-1] over poses and targets.
  std::vector<std::vector<std::vector<double>>> errors(methods.size(),
                                                       std::vector<std::vector<double>>(4));
  std::vector<std::vector<std::vector<double>>> saturated(methods.size(),
                                                          std::vector<std::vector<double>>(3));
  int identified = 0, tried = 0;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  for (int pose = 0; pose < pose_count; ++pose) {
    sim::Scene scene = sim::DefaultScene();
    scene.seed = 100 + pose;
    // Poses around the default one that keep the four discs in view and facing the camera.
    auto& p = scene.arm.initial_pulses_us;
    if (pose > 0) {
      p[0] = tofarm::arm::kNeutralPulseUs + 120 * uni(rng);  // base ±11°
      p[1] = tofarm::arm::kNeutralPulseUs + 250 * uni(rng);  // shoulder ±22°
      p[2] = tofarm::arm::kNeutralPulseUs + 250 * uni(rng);  // elbow
      p[3] = tofarm::arm::kNeutralPulseUs + 300 * uni(rng);  // wrist
    }
    sim::Simulation s(scene);
    const tof::Frame frame = s.camera().CaptureAveraged(average);
    const sim::SimTruth truth = s.Truth();
    ++tried;
    for (std::size_t m = 0; m < methods.size(); ++m) {
      targets::TargetFinder finder(s.camera().model(), Config(scene, methods[m]));
      const targets::FoundTargets& found = finder.Find(frame);
      if (m == 0) identified += found.identification.identified();
      if (m == 0 && !found.identification.identified()) {
        std::printf("pose %d (base %.0f shoulder %.0f elbow %.0f wrist %.0f us): %zu targets, not "
                    "identified: %s\n",
                    pose, p[0], p[1], p[2], p[3], found.targets.size(),
                    found.identification.reason.c_str());
      }
      if (!found.identification.identified()) continue;
      for (const auto& t : found.targets) {
        if (!t.name) continue;
        const auto p_true = truth.Target(*t.name);
        if (!p_true) continue;
        errors[m][static_cast<int>(*t.name)].push_back((t.observation.p_C - *p_true).norm() * 1e3);
      }
      // Saturation: per disc, NaN its 1..3 brightest pixels and re-estimate that disc.
      const targets::Segmentation& seg = finder.segmentation();
      targets::CentroidConfig ccfg;
      ccfg.method = methods[m];
      targets::CentroidEstimator est(s.camera().model(), ccfg);
      for (std::size_t k = 0; k < found.targets.size(); ++k) {
        const auto& t = found.targets[k];
        if (!t.name) continue;
        const auto p_true = truth.Target(*t.name);
        const targets::Component* comp = &seg.components[k];  // targets follow the components
        if (!p_true) continue;
        std::vector<int> px(seg.pixels.begin() + comp->first_pixel,
                            seg.pixels.begin() + comp->first_pixel + comp->area);
        std::sort(px.begin(), px.end(),
                  [&](int a, int b) { return frame.amplitude[a] > frame.amplitude[b]; });
        for (int nan = 1; nan <= 3; ++nan) {
          tof::Frame f = frame;
          for (int q = 0; q < nan; ++q) {
            const int i = px[q];
            f.x[i] = f.y[i] = f.z[i] = f.distance[i] = NAN;
            f.flags[i] = tof::kPixelSaturated;
          }
          targets::Segmenter segmenter;
          const targets::Segmentation s2 = segmenter.Segment(f);
          // The component holding the disc's brightest pixel.
          for (const auto& c : s2.components) {
            bool holds = false;
            for (int k = 0; k < c.area && !holds; ++k) holds = s2.pixels[c.first_pixel + k] == px[0];
            if (!holds) continue;
            const auto o = est.Estimate(f, s2, c);
            saturated[m][nan - 1].push_back((o.p_C - *p_true).norm() * 1e3);
          }
        }
      }
    }
  }
  std::printf("targets accuracy: default scene, %d poses, %d-frame averages; identified %d of %d\n",
              pose_count, average, identified, tried);
  std::printf("%-9s | %-26s | %-26s | %s\n", "target", "plane-area median/max mm",
              "Eq. 6 median/max mm", "Eq. 6 / plane-area (median)  bar 0.3 mm");
  bool pass = identified == tried;
  for (int t = 0; t < 4; ++t) {
    const double pm = Median(errors[0][t]), em = Median(errors[1][t]);
    pass = pass && pm <= 0.3;
    std::printf("%-9s | %11.3f / %-12.3f | %11.3f / %-12.3f | %6.2fx   %s (%zu poses)\n",
                names[t].c_str(), pm, Max(errors[0][t]), em, Max(errors[1][t]), em / pm,
                pm <= 0.3 ? "pass" : "FAIL", errors[0][t].size());
  }
  std::printf("\nsaturation on the simulated discs (28 mm), 1-3 brightest pixels NaN, error vs truth "
              "over every disc and pose:\n");
  for (int nan = 1; nan <= 3; ++nan) {
    const double pm = Median(saturated[0][nan - 1]), em = Median(saturated[1][nan - 1]);
    std::printf("  %d NaN: plane-area median %.3f mm (max %.3f; bar 0.3 mm: %s), Eq. 6 median %.3f mm "
                "(max %.3f), Eq. 6 / plane-area %.1fx\n",
                nan, pm, Max(saturated[0][nan - 1]), pm <= 0.3 ? "pass" : "FAIL", em,
                Max(saturated[1][nan - 1]), em / pm);
  }
  std::printf("\naccuracy bar (median <= 0.3 mm for every target, all poses identified): %s\n",
              pass ? "pass" : "FAIL");
  return 0;
}
