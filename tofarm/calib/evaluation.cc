#include "tofarm/calib/evaluation.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"

namespace tofarm::calib {

using common::Vector3;

double CalibrationErrors::worst_gain_error_percent() const {
  double w = 0;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    if (calibrated[j]) w = std::max(w, std::abs(gain_error_percent[j]));
  }
  return w;
}

double CalibrationErrors::worst_offset_error_deg() const {
  double w = 0;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    if (calibrated[j]) w = std::max(w, std::abs(offset_error_deg[j]));
  }
  return w;
}

CalibrationErrors CompareWithTruth(const Calibration& calibration, const arm::ArmModel& true_arm,
                                   const common::RigidTransform& true_X_CB,
                                   const std::vector<TruthPose>& poses) {
  CalibrationErrors e;
  const arm::ArmModel& est = calibration.arm;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    e.calibrated[j] = calibration.servos[j].calibrated;
    e.gain_error_percent[j] =
        100.0 * (est.servos[j].gain_deg_per_us - true_arm.servos[j].gain_deg_per_us) / true_arm.servos[j].gain_deg_per_us;
    e.offset_error_deg[j] = est.servos[j].offset_deg - true_arm.servos[j].offset_deg;
  }
  // The base: arm directions at 1500 µs in C, compared about the true base axis.
  const Vector3 z_true = true_X_CB.linear().col(2);
  auto direction = [](const common::RigidTransform& X_CB, double offset_deg) {
    const double a = common::DegToRad(offset_deg);
    return Vector3(X_CB.linear() * Vector3(std::cos(a), std::sin(a), 0));
  };
  const Vector3 d_est = direction(calibration.X_CB, est.servos[0].offset_deg);
  const Vector3 d_true = direction(true_X_CB, true_arm.servos[0].offset_deg);
  e.offset_error_deg[0] = common::RadToDeg(std::atan2(z_true.dot(d_true.cross(d_est)), d_true.dot(d_est)));
  e.base_point_error_mm = (calibration.X_CB.translation() - true_X_CB.translation()).norm() * 1e3;
  const double c = std::clamp(calibration.X_CB.linear().col(2).dot(z_true), -1.0, 1.0);
  e.base_axis_error_deg = common::RadToDeg(std::acos(c));

  double sum2 = 0;
  for (const TruthPose& pose : poses) {
    const arm::ArmPoints p_B = arm::ForwardKinematics(est.geometry, arm::AnglesFromPulses(est, pose.pulses));
    const double d = (calibration.X_CB * p_B.tcp - pose.p_CE).norm() * 1e3;
    sum2 += d * d;
    e.tcp_errors_mm.push_back(d);
    e.tcp_max_mm = std::max(e.tcp_max_mm, d);
  }
  e.poses = static_cast<int>(poses.size());
  if (e.poses > 0) e.tcp_rms_mm = std::sqrt(sum2 / e.poses);
  return e;
}

std::vector<arm::PulseWidths> RandomPulseVectors(
    const arm::ArmModel& arm, int n, std::uint64_t seed,
    const std::array<double, arm::kKinematicJointCount>& half_span_us,
    const std::function<bool(const arm::PulseWidths&)>& accept) {
  if (n < 0) throw std::invalid_argument("RandomPulseVectors: n must be >= 0");
  // A seed below 2^32 seeds the engine directly (the poses of every earlier run); a larger
  // one through both of its halves.
  std::seed_seq wide{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
  std::mt19937 rng = seed <= 0xFFFFFFFFu ? std::mt19937(static_cast<std::uint32_t>(seed))
                                         : std::mt19937(wide);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<arm::PulseWidths> out;
  for (int attempt = 0; static_cast<int>(out.size()) < n; ++attempt) {
    if (attempt > 1000 * (n + 1)) {
      throw std::runtime_error("RandomPulseVectors: could not find " + std::to_string(n) +
                               " acceptable pulse vectors");
    }
    arm::PulseWidths p;
    p = arm::NeutralPulses();
    bool ok = true;
    for (int j = 0; j < arm::kKinematicJointCount && ok; ++j) {
      const arm::ServoMap& s = arm.servos[j];
      p[j] = std::round(arm::kNeutralPulseUs + half_span_us[j] * unit(rng));
      const double angle = s.AngleDeg(p[j]);
      ok = p[j] >= s.min_us && p[j] <= s.max_us && angle >= s.min_angle_deg && angle <= s.max_angle_deg;
    }
    if (ok && (!accept || accept(p))) out.push_back(p);
  }
  return out;
}

}  // namespace tofarm::calib
