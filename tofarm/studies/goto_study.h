#pragma once
/// Gotos on the simulator against its truth, shared by bench/goto_bench and the tests: random
/// reachable camera-frame targets and the landed error of each goto.

#include <cstdint>
#include <vector>

#include "tofarm/motion/goto.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::studies {

/// A camera-frame target and the gripper pitch to reach it with.
struct GotoTarget {
  common::Vector3 p_CE = common::Vector3::Zero();  ///< C, m
  double pitch = 0;                                 ///< rad (IkPitch convention)
};

/// `n` targets (seeded): the calibrated model's tool centre point for random pulse vectors
/// within {250, 300, 300, 400} µs of neutral (base, shoulder, elbow, wrist; where the
/// calibration looked, so the discs face the camera), each accepted by the joint commander
/// with its approach and keeping the tool centre point and the wrist 20 mm above the
/// workspace's table plane; each joint's pulse then moved by a seeded uniform fraction of a
/// µs in [−0.5, 0.5), so that the targets' exact pulses are not whole µs (a user's are not).
std::vector<GotoTarget> RandomGotoTargets(const motion::CalibratedArm& cal, int n, std::uint32_t seed);

struct GotoStats {
  std::vector<double> landed_error;  ///< per target, m (truth against the target)
  double rms = 0, max = 0;           ///< m
  int unreachable = 0;
  int corrections_applied = 0;  ///< correction moves over all gotos
  int without_measurement = 0;  ///< gotos whose last pose had no trusted tool disc
  double wall_s_per_goto = 0;
  double real_hardware_s_per_goto = 0;  ///< by the time model
};

/// Runs one goto per target on `simulation` (one after the other, the arm going from one to
/// the next) and measures each landing against the simulator's truth.
GotoStats RunGotos(sim::Simulation& simulation, const motion::CalibratedArm& cal,
                   const std::vector<GotoTarget>& targets, const motion::GotoConfig& config);

}  // namespace tofarm::studies
