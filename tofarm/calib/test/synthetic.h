#pragma once
// Seeded synthetic calibration data for the estimator tests: a known arm (gains and
// offsets perturbed from nominal), a known X_CB, and target observations from the arm's
// forward kinematics with Gaussian noise. No simulator involved.

#include <random>

#include "tofarm/arm/kinematics.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/common/units.h"
#include "tofarm/tof/range_correction.h"

namespace tofarm::calib::testing {

struct Truth {
  arm::ArmModel arm;
  common::RigidTransform X_CB;
};

// A camera `distance` m from the arm on its targets' side, looking at the arm's middle,
// tilted by `tilt_deg` about its optical axis and turned `yaw_deg` about the base axis.
inline common::RigidTransform CameraPose(double distance, double yaw_deg, double tilt_deg) {
  using common::Vector3;
  const double yaw = common::DegToRad(90.0 + yaw_deg);
  const Vector3 look_at(0.12, 0.0, 0.12);
  const Vector3 eye = look_at + distance * Vector3(std::cos(yaw), std::sin(yaw), 0.25).normalized();
  const Vector3 f = (look_at - eye).normalized();
  const Vector3 x = f.cross(Vector3::UnitZ()).normalized();
  const Vector3 y = f.cross(x);
  common::Matrix3 R_BC;
  R_BC << x, y, f;
  R_BC = R_BC * Eigen::AngleAxisd(common::DegToRad(tilt_deg), Vector3::UnitZ()).toRotationMatrix();
  return common::MakeTransform(R_BC, eye).inverse();
}

inline Truth MakeTruth(std::uint32_t seed, bool tool_target = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Truth t;
  t.arm = arm::Al5dPreset();
  if (!tool_target) t.arm.geometry.tool_target.reset();
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    t.arm.servos[j].gain_deg_per_us *= 1.0 + 0.08 * u(rng);
    t.arm.servos[j].offset_deg += 8.0 * u(rng);
  }
  t.X_CB = CameraPose(0.9 + 0.3 * u(rng), 20 * u(rng), 10 * u(rng));
  return t;
}

// The truth expressed in the estimator's gauge: the base keeps the nominal offset, so B
// turns about z by the true offset's difference from nominal.
inline Truth InNominalBaseGauge(const Truth& truth, const arm::ArmModel& nominal) {
  Truth g = truth;
  const double d = common::DegToRad(truth.arm.servos[0].offset_deg - nominal.servos[0].offset_deg);
  g.X_CB = truth.X_CB * common::RigidTransform(Eigen::AngleAxisd(d, common::Vector3::UnitZ()));
  g.arm.servos[0].offset_deg = nominal.servos[0].offset_deg;
  return g;
}

inline TargetPositions Observe(const Truth& truth, const arm::PulseWidths& pulses, double noise,
                               std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const arm::ArmPoints p_B = arm::ForwardKinematics(truth.arm.geometry, arm::AnglesFromPulses(truth.arm, pulses));
  TargetPositions p_CT = TargetsOf(arm::TransformPoints(truth.X_CB, p_B));
  for (auto& p : p_CT) {
    if (p) *p += noise * common::Vector3(n(rng), n(rng), n(rng));
  }
  return p_CT;
}

/// The paper's plan (the default before the designed plan): the tests of the sweeps' structure
/// and the synthetic data are written for it.
inline ProcedureConfig PaperPlan() {
  ProcedureConfig config;
  config.plan = PlanKind::kPaper;
  return config;
}

inline CalibrationData Synthesize(const Truth& truth, double noise, std::uint32_t seed,
                                  const ProcedureConfig& config = PaperPlan()) {
  std::mt19937 rng(seed);
  arm::ArmModel nominal = arm::Al5dPreset();
  nominal.geometry.tool_target = truth.arm.geometry.tool_target;
  CalibrationData data;
  for (const PlannedPose& planned : PlanCalibration(nominal, config)) {
    data.poses.push_back({planned.role, planned.swept, planned.pulses, Observe(truth, planned.pulses, noise, rng), {}, 0});
  }
  return data;
}

// Puts the range error `model` into every measured target position: the camera reports the
// range r = r_true + e(r) along the true ray (solved by fixed-point iteration, as the
// simulator adds the error to the measured phase).
inline void AddRangeError(CalibrationData& data, const tof::RangeCorrection& model) {
  for (PoseObservation& pose : data.poses) {
    for (auto& p : pose.p_CT) {
      if (!p) continue;
      const double r_true = p->norm();
      double r = r_true;
      for (int i = 0; i < 10; ++i) r = r_true + model.Error(r);
      *p *= r / r_true;
    }
  }
}

}  // namespace tofarm::calib::testing
