#include "apps/tofarm/sim_calibration.h"

#include <stdexcept>

#include "tofarm/arm/kinematics.h"

namespace tofarm::apps {

arm::ArmModel NominalArmFor(const sim::Scene& scene) {
  arm::ArmModel nominal = arm::Al5dPreset();
  const arm::ArmModel& truth = scene.arm.model;
  nominal.name = truth.name;
  nominal.geometry = truth.geometry;
  nominal.preferred_branch = truth.preferred_branch;
  for (int j = 0; j < arm::kJointCount; ++j) {
    nominal.servos[j].channel = truth.servos[j].channel;
    nominal.servos[j].min_us = truth.servos[j].min_us;
    nominal.servos[j].max_us = truth.servos[j].max_us;
    nominal.servos[j].min_angle_deg = truth.servos[j].min_angle_deg;
    nominal.servos[j].max_angle_deg = truth.servos[j].max_angle_deg;
  }
  return nominal;
}

calib::CalibrationRun CalibrateInSimulation(sim::Simulation& simulation,
                                            const calib::ProcedureConfig& procedure,
                                            const calib::EstimatorConfig& estimator,
                                            const calib::ProgressFn& progress) {
  if (!simulation.scene().arm.present) {
    throw std::invalid_argument("calibrate: the scene has no arm");
  }
  const arm::ArmModel nominal = NominalArmFor(simulation.scene());
  const calib::FindTargetsFn find = calib::MakeTargetFinder(simulation.camera().model(), nominal);
  return calib::Calibrate(simulation.controller(), simulation.camera(), nominal, find, procedure,
                          estimator, progress);
}

calib::CalibrationErrors EvaluateInSimulation(sim::Simulation& simulation,
                                              const calib::Calibration& calibration, int poses,
                                              std::uint32_t seed) {
  if (poses < 1) throw std::invalid_argument("evaluate: --poses must be at least 1");
  const sim::Scene& scene = simulation.scene();
  const arm::ArmModel& truth = scene.arm.model;
  const common::RigidTransform X_WB = scene.arm.X_WB();
  auto above_table = [&](const arm::PulseWidths& p) {
    const arm::ArmPoints pts = arm::ForwardKinematics(truth.geometry, arm::AnglesFromPulses(truth, p));
    return (X_WB * pts.tcp).z() > 0.02 && (X_WB * pts.wrist).z() > 0.02 && (X_WB * pts.elbow).z() > 0.02;
  };
  const std::vector<arm::PulseWidths> pulses =
      calib::RandomPulseVectors(truth, poses, seed, {400, 450, 500, 600}, above_table);
  std::vector<calib::TruthPose> truth_poses;
  for (const arm::PulseWidths& p : pulses) {
    std::vector<control::ChannelPulse> move;
    for (int j = 0; j < arm::kJointCount; ++j) move.push_back({truth.servos[j].channel, p[j]});
    simulation.controller().Move(move, 1.0);
    if (!simulation.controller().WaitUntilDone(10.0)) {
      throw std::runtime_error("evaluate: a simulated move did not finish");
    }
    simulation.controller().Sleep(0.5);
    const sim::SimTruth t = simulation.Truth();
    if (!t.tcp_C) throw std::runtime_error("evaluate: the simulator reports no tool centre point");
    truth_poses.push_back({p, *t.tcp_C});
  }
  return calib::CompareWithTruth(calibration, truth, simulation.Truth().X_CB(), truth_poses);
}

}  // namespace tofarm::apps
