#include "tofarm/studies/simulated_calibration.h"

#include <stdexcept>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"
#include "tofarm/control/joint_commander.h"

namespace tofarm::studies {

calib::FindTargetsFn SimulatedTargetFinder(sim::Simulation& simulation, const arm::ArmModel& nominal,
                                           targets::TargetFinderConfig config) {
  config.centroid.common_mode_range_sigma = common::MmToM(simulation.scene().camera.sensor.range_jitter_mm);
  return calib::MakeTargetFinder(simulation.camera().model(), nominal, config);
}

calib::CalibrationRun CalibrateInSimulation(sim::Simulation& simulation, const arm::ArmModel& nominal,
                                            const calib::ProcedureConfig& procedure,
                                            const calib::EstimatorConfig& estimator,
                                            const calib::ProgressFn& progress) {
  if (!simulation.scene().arm.present) {
    throw std::invalid_argument("calibrate: the scene has no arm");
  }
  const calib::FindTargetsFn find = SimulatedTargetFinder(simulation, nominal);
  return calib::Calibrate(simulation.controller(), simulation.camera(), nominal, find, procedure,
                          estimator, progress);
}

calib::BeforeCaptureFn SeedByCaptureNumber(sim::Simulation& simulation, std::uint64_t seed) {
  return [&simulation, seed](int index) {
    // Distinct, well-mixed seeds per capture (the sensor's Reseed spreads them with SplitMix64).
    simulation.camera().sensor().Reseed(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(index));
  };
}

calib::CalibrationErrors EvaluateInSimulation(sim::Simulation& simulation,
                                              const calib::Calibration& calibration, int poses,
                                              std::uint64_t seed, bool calibrated_side) {
  if (poses < 1) throw std::invalid_argument("evaluate: --poses must be at least 1");
  const sim::Scene& scene = simulation.scene();
  if (!scene.arm.present) throw std::invalid_argument("evaluate: the scene has no arm");
  const arm::ArmModel& truth = scene.arm.model;
  const common::RigidTransform X_WB = scene.arm.X_WB();
  control::CommanderConfig moves;
  moves.calibrated_side = calibrated_side;
  moves.move_time_s = 1.0;
  control::JointCommander commander(simulation.controller(), calibration.arm, moves);
  auto usable = [&](const arm::PulseWidths& p) {
    if (commander.CheckApproach(p)) return false;
    const arm::ArmPoints pts = arm::ForwardKinematics(truth.geometry, arm::AnglesFromPulses(truth, p));
    return (X_WB * pts.tcp).z() > 0.02 && (X_WB * pts.wrist).z() > 0.02 && (X_WB * pts.elbow).z() > 0.02;
  };
  const std::vector<arm::PulseWidths> pulses =
      calib::RandomPulseVectors(truth, poses, seed, {400, 450, 500, 600}, usable);
  std::vector<calib::TruthPose> truth_poses;
  for (const arm::PulseWidths& p : pulses) {
    commander.MoveTo(p);
    commander.Settle(0.5);
    const sim::SimTruth t = simulation.Truth();
    if (!t.tcp_C) throw std::runtime_error("evaluate: the simulator reports no tool centre point");
    truth_poses.push_back({p, *t.tcp_C});
  }
  return calib::CompareWithTruth(calibration, truth, simulation.Truth().X_CB(), truth_poses);
}

}  // namespace tofarm::studies
