#pragma once
/// Comparing a calibration with the truth (a simulator's or a synthetic data set's):
/// tool-centre-point error in C, each servo's gain and offset error and the base point's
/// error. The truth is plain data (an arm model with the true maps and the true X_CB), so
/// this module still knows nothing of the simulator.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/calib/calibration_file.h"

namespace tofarm::calib {

/// Errors of a calibration against the truth.
struct CalibrationErrors {
  int poses = 0;
  double tcp_rms_mm = 0;  ///< |p_CE predicted − p_CE true| over the poses
  double tcp_max_mm = 0;
  std::vector<double> tcp_errors_mm;  ///< per pose, in the order given
  /// (gain − true gain) / true gain, %, per joint (positioning joints).
  std::array<double, arm::kKinematicJointCount> gain_error_percent{};
  /// Offset error, deg. The base's is gauge-free: the angle about the true base axis between
  /// the estimated and the true arm direction in C at 1500 µs.
  std::array<double, arm::kKinematicJointCount> offset_error_deg{};
  std::array<bool, arm::kKinematicJointCount> calibrated{};
  double base_point_error_mm = 0;  ///< |p_CB − p_CB true|
  double base_axis_error_deg = 0;  ///< angle between the estimated and the true base axes
  /// Worst |gain error| and |offset error| over the calibrated joints.
  double worst_gain_error_percent() const;
  double worst_offset_error_deg() const;
};

/// A pose and where the tool centre point truly was (C, m).
struct TruthPose {
  arm::PulseWidths pulses{};
  common::Vector3 p_CE = common::Vector3::Zero();
};

/// Compares `calibration` with the true arm and X_CB. `poses` give the true TCP (measured
/// by the simulator, so backlash, deadband and droop are in it); the TCP error is their
/// RMS and max.
CalibrationErrors CompareWithTruth(const Calibration& calibration, const arm::ArmModel& true_arm,
                                   const common::RigidTransform& true_X_CB,
                                   const std::vector<TruthPose>& poses);

/// `n` random pulse vectors (seeded) within `half_span_us` of 1500 µs per positioning joint,
/// inside the servo limits, whose joint angles by `arm`'s maps are within the joint limits
/// and for which `accept` (if given) says yes (e.g. the tool stays above the table).
std::vector<arm::PulseWidths> RandomPulseVectors(
    const arm::ArmModel& arm, int n, std::uint64_t seed,
    const std::array<double, arm::kKinematicJointCount>& half_span_us,
    const std::function<bool(const arm::PulseWidths&)>& accept = {});

}  // namespace tofarm::calib
