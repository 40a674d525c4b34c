#pragma once
/// The seeded scenes the calibration and goto benchmarks share: the default scene and five
/// other camera placements, each arm's true servo maps perturbed from nominal by up to ±8 %
/// in gain and ±8° in offset.

#include <string>
#include <vector>

#include "tofarm/sim/scene.h"

namespace tofarm::studies {

struct NamedScene {
  std::string name;
  sim::Scene scene;
};

/// "default", "tilted 20deg", "oblique 45deg", "at 1.3 m", "high, looking down",
/// "left 25deg, tilted -10deg" (seeds 1–6; perturbation seeds 100–105).
std::vector<NamedScene> BenchScenes();

/// Sets every servo's deadband (µs) and backlash (deg).
void SetServoPlay(sim::Scene& scene, double deadband_us, double backlash_deg);

}  // namespace tofarm::studies
