#include "tofarm/objects/arm_volume.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tofarm::objects {

using common::Vector3;

void ArmVolumeConfig::Validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("arm volume: ") + name + " must be > 0");
  };
  positive(base_radius, "base_radius");
  positive(link_radius, "link_radius");
  positive(default_table_below_base, "default_table_below_base");
  if (!(margin >= 0) || !std::isfinite(margin)) throw std::invalid_argument("arm volume: margin must be >= 0");
  if (!(touch_distance >= 0) || !std::isfinite(touch_distance)) {
    throw std::invalid_argument("arm volume: touch_distance must be >= 0");
  }
}

ArmVolume::ArmVolume(const arm::ArmModel& arm, const common::RigidTransform& X_CB, const arm::PulseWidths& pulses,
                     const ArmVolumeConfig& config)
    : config_(config) {
  config_.Validate();
  const arm::JointAngles q = arm::AnglesFromPulses(arm, pulses);
  const arm::ArmPoints p = arm::ForwardKinematics(arm.geometry, q);
  const double below = arm.workspace.table_below_base.value_or(config_.default_table_below_base);
  const double base_r = config_.base_radius + config_.margin, link_r = config_.link_radius + config_.margin;
  // The fingers reach 10 mm beyond the tool centre point, along the gripper.
  const Vector3 grip = p.tcp - p.wrist;
  const Vector3 tips = grip.norm() > 0 ? Vector3(p.tcp + 0.010 * grip.normalized()) : p.tcp;
  capsules_ = {{X_CB * Vector3(0, 0, -below), X_CB * Vector3::Zero(), base_r},
               {X_CB * p.shoulder, X_CB * p.elbow, link_r},
               {X_CB * p.elbow, X_CB * p.wrist, link_r},
               {X_CB * p.wrist, X_CB * tips, link_r}};
}

double ArmVolume::Clearance(const Vector3& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Capsule& c : capsules_) {
    const Vector3 ab = c.b_C - c.a_C;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - c.a_C).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (c.a_C + t * ab)).norm() - c.radius);
  }
  return best;
}

std::vector<std::uint8_t> ArmVolume::Mask(const tof::Frame& f) const {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(f.pixel_count()), 0);
  for (int i = 0; i < f.pixel_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!f.valid(i)) continue;
    mask[k] = Clearance(Vector3(f.x[k], f.y[k], f.z[k])) < 0 ? 1 : 0;
  }
  return mask;
}

}  // namespace tofarm::objects
