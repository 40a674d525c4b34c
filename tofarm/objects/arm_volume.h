#pragma once
/// The space the arm's own body takes, from a calibration and the pose it is parked at: a
/// column around the base axis from the table up to the shoulder, and capsules around the
/// links' centre lines (shoulder → elbow → wrist → 10 mm beyond the tool centre point, the
/// fingers' tips). Object finding masks the pixels whose x, y, z lie inside it (the arm's
/// predicted silhouette, so an arm that did not park exactly where it was for the background
/// is not a new object), and calls an object whose pixels come within `touch_distance` of it
/// one that touches the arm: a pick would collide with it, so it is refused.
///
/// The radii are of the AL5D with its targets (docs/objects.md): the simulated base housing
/// is 47 mm in radius, and the targets stand 44 mm off the links' centre plane with a 14 mm
/// radius, so 46 mm from the centre line; a margin covers the calibration's error and the
/// servos' backlash. Frames: C camera, B arm base. Metres.

#include <cstdint>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"
#include "tofarm/tof/frame.h"

namespace tofarm::objects {

struct ArmVolumeConfig {
  double base_radius = 0.047;  ///< the base column's radius, m
  double link_radius = 0.046;  ///< the capsules' radius around the links' centre lines, m
  double margin = 0.010;       ///< added to both radii, m
  /// An object's pixel this far outside the volume, or nearer, touches the arm, m.
  double touch_distance = 0.015;
  /// How far below B the base column reaches when the arm's workspace has no table, m.
  double default_table_below_base = 0.070;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

class ArmVolume {
 public:
  /// `pulses`: where the arm is parked (its rest pose). Throws std::invalid_argument for an
  /// invalid config.
  ArmVolume(const arm::ArmModel& arm, const common::RigidTransform& X_CB, const arm::PulseWidths& pulses,
            const ArmVolumeConfig& config = {});

  /// Distance of p_C outside the volume, m: negative inside.
  double Clearance(const common::Vector3& p_C) const;
  /// 1 for each pixel of `frame` whose x, y, z lie inside the volume, 0 elsewhere (and where
  /// invalid): DetectChanges' exclusion mask.
  std::vector<std::uint8_t> Mask(const tof::Frame& frame) const;
  const ArmVolumeConfig& config() const { return config_; }

 private:
  struct Capsule {
    common::Vector3 a_C, b_C;
    double radius;
  };
  std::vector<Capsule> capsules_;
  ArmVolumeConfig config_;
};

}  // namespace tofarm::objects
