#include "tofarm/studies/goto_study.h"

#include <chrono>
#include <cmath>
#include <random>

#include "tofarm/calib/evaluation.h"
#include "tofarm/calib/procedure.h"

namespace tofarm::studies {

std::vector<GotoTarget> RandomGotoTargets(const motion::CalibratedArm& cal, int n, std::uint32_t seed) {
  const double approach_us = calib::ProcedureConfig{}.overshoot_us;
  const double floor = cal.arm.workspace.table_below_base ? -*cal.arm.workspace.table_below_base + 0.02 : -1e9;
  auto usable = [&](const arm::PulseWidths& p) {
    const arm::ArmPoints pts = arm::ForwardKinematics(cal.arm.geometry, arm::AnglesFromPulses(cal.arm, p));
    return !control::CheckApproach(cal.arm, p, approach_us) && pts.tcp.z() > floor && pts.wrist.z() > floor;
  };
  std::vector<GotoTarget> out;
  // A user's target is anywhere, not where the model's exact pulses are whole µs: each
  // positioning joint's pulse moves by a uniform fraction of a µs in [−0.5, 0.5), so the
  // gotos meet the SSC-32's whole-µs resolution as a user's do.
  std::mt19937_64 rng(seed ^ 0x5bd1e995u);
  std::uniform_real_distribution<double> fraction(-0.5, 0.5);
  for (arm::PulseWidths p : calib::RandomPulseVectors(cal.arm, n, seed, {250, 300, 300, 400}, usable)) {
    for (int j = 0; j < arm::kKinematicJointCount; ++j) p[j] += fraction(rng);
    const arm::JointAngles q = arm::AnglesFromPulses(cal.arm, p);
    out.push_back({cal.X_CB * arm::ForwardKinematics(cal.arm.geometry, q).tcp, arm::IkPitch(cal.arm.geometry, q)});
  }
  return out;
}

GotoStats RunGotos(sim::Simulation& simulation, const motion::CalibratedArm& cal,
                   const std::vector<GotoTarget>& targets, const motion::GotoConfig& config) {
  control::CommanderConfig commander_config;
  commander_config.approach_us = calib::ProcedureConfig{}.overshoot_us;
  control::JointCommander commander(simulation.controller(), cal.arm, commander_config);
  GotoStats stats;
  double sum2 = 0, wall = 0, real = 0;
  int reached = 0;
  for (const GotoTarget& t : targets) {
    const auto start = std::chrono::steady_clock::now();
    const motion::GotoResult r = motion::Goto(commander, &simulation.camera(), cal, t.p_CE, t.pitch, config);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!r.reachable) {
      ++stats.unreachable;
      continue;
    }
    ++reached;
    real += r.real_hardware_s;
    stats.corrections_applied += static_cast<int>(r.iterations.size()) - 1;
    if (!r.iterations.back().correction) ++stats.without_measurement;
    const double e = (*simulation.Truth().tcp_C - t.p_CE).norm();
    stats.landed_error.push_back(e);
    sum2 += e * e;
    stats.max = std::max(stats.max, e);
  }
  if (reached > 0) {
    stats.rms = std::sqrt(sum2 / reached);
    stats.real_hardware_s_per_goto = real / reached;
  }
  if (!targets.empty()) stats.wall_s_per_goto = wall / targets.size();
  return stats;
}

}  // namespace tofarm::studies
