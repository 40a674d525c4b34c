#include "tofarm/calib/angle_measurement.h"

#include <cmath>

#include "tofarm/common/units.h"

namespace tofarm::calib {

using common::Vector3;

double WrapAngle(double angle) {
  double a = std::remainder(angle, 2.0 * common::kPi);
  if (a <= -common::kPi) a += 2.0 * common::kPi;
  return a;
}

std::optional<double> MeasureBaseYaw(const TargetPositions& p_BT, double target_offset) {
  std::optional<double> theta;
  if (const auto& s = p_BT[static_cast<int>(arm::Target::kShoulder)]) {
    if (std::hypot(s->x(), s->y()) > 1e-9) theta = std::atan2(-s->x(), s->y());
  }
  if (!theta) {
    for (int k = 1; k < arm::kTargetCount && !theta; ++k) {
      const auto& p = p_BT[k];
      if (!p) continue;
      const double rho2 = p->x() * p->x() + p->y() * p->y();
      if (rho2 <= target_offset * target_offset) continue;
      const double r = std::sqrt(rho2 - target_offset * target_offset);
      theta = std::atan2(p->y(), p->x()) - std::atan2(target_offset, r);
    }
  }
  if (!theta) return std::nullopt;
  // Gauss–Newton on Σ (p·n(θ) − offset)², dn/dθ = −u(θ).
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Vector3 u(std::cos(*theta), std::sin(*theta), 0), n(-std::sin(*theta), std::cos(*theta), 0);
    double g = 0, h = 0;
    for (int k = 0; k < arm::kTargetCount; ++k) {
      if (!p_BT[k]) continue;
      const double r = p_BT[k]->dot(n) - target_offset;
      const double j = -p_BT[k]->dot(u);
      g += j * r;
      h += j * j;
    }
    if (h <= 1e-12) break;
    const double step = -g / h;
    *theta += step;
    if (std::abs(step) < 1e-14) break;
  }
  return WrapAngle(*theta);
}

MeasuredAngles MeasureJointAngles(const TargetPositions& p_BT, double base_yaw) {
  MeasuredAngles m;
  m.base = base_yaw;
  const Vector3 u(std::cos(base_yaw), std::sin(base_yaw), 0);
  auto pitch = [&](int from, int to) -> std::optional<double> {
    if (!p_BT[from] || !p_BT[to]) return std::nullopt;
    const Vector3 d = *p_BT[to] - *p_BT[from];
    return std::atan2(d.z(), d.dot(u));
  };
  const auto a1 = pitch(0, 1), a2 = pitch(1, 2), a3 = pitch(2, 3);
  if (a1) m.shoulder = WrapAngle(*a1);
  if (a1 && a2) m.elbow = WrapAngle(*a2 - *a1);
  if (a2 && a3) m.wrist = WrapAngle(*a3 - *a2);
  return m;
}

}  // namespace tofarm::calib
