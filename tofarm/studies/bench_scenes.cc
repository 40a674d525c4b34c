#include "tofarm/studies/bench_scenes.h"

#include <random>

#include "tofarm/common/units.h"

namespace tofarm::studies {
namespace {

void Perturb(sim::Scene& scene, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    scene.arm.model.servos[j].gain_deg_per_us *= 1.0 + 0.08 * u(rng);
    scene.arm.model.servos[j].offset_deg += 8.0 * u(rng);
  }
}

}  // namespace

std::vector<NamedScene> BenchScenes() {
  std::vector<NamedScene> v;
  const sim::Scene base = sim::DefaultScene();
  const common::Vector3 look = base.camera.look_at_W;
  auto add = [&](const std::string& name, std::uint64_t seed, auto&& edit) {
    sim::Scene s = base;
    s.seed = seed;
    edit(s);
    v.push_back({name, s});
  };
  add("default", 1, [](sim::Scene&) {});
  add("tilted 20deg", 2, [](sim::Scene& s) { s.camera.roll = common::DegToRad(20); });
  add("oblique 45deg", 3, [&](sim::Scene& s) {
    const common::Vector3 d = s.camera.position_W - look;
    const Eigen::AngleAxisd turn(common::DegToRad(45), common::Vector3::UnitZ());
    s.camera.position_W = look + turn * d;
  });
  add("at 1.3 m", 4, [&](sim::Scene& s) {
    const common::Vector3 d = s.camera.position_W - look;
    s.camera.position_W = look + d * (1.3 / d.norm());
  });
  add("high, looking down", 5, [&](sim::Scene& s) {
    s.camera.position_W = look + common::Vector3(0.0, 0.70, 0.55);
  });
  add("left 25deg, tilted -10deg", 6, [&](sim::Scene& s) {
    const common::Vector3 d = s.camera.position_W - look;
    const Eigen::AngleAxisd turn(common::DegToRad(-25), common::Vector3::UnitZ());
    s.camera.position_W = look + turn * d;
    s.camera.roll = common::DegToRad(-10);
  });
  for (std::size_t i = 0; i < v.size(); ++i) Perturb(v[i].scene, 100 + static_cast<std::uint32_t>(i));
  return v;
}

void SetServoPlay(sim::Scene& scene, double deadband_us, double backlash_deg) {
  for (auto& d : scene.arm.dynamics) {
    d.deadband_us = deadband_us;
    d.backlash_deg = backlash_deg;
  }
}

}  // namespace tofarm::studies
