#include "tofarm/targets/disc_visibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tofarm/common/units.h"

namespace tofarm::targets {

using common::Vector3;

void DiscVisibilityConfig::Validate() const {
  if (rings < 1 || rings > 64) {
    throw std::invalid_argument("disc visibility: rings " + std::to_string(rings) + " must be in [1, 64]");
  }
  if (!(edge_margin >= 0 && edge_margin < 0.1)) {
    throw std::invalid_argument("disc visibility: edge_margin " + std::to_string(edge_margin) + " m must be in [0, 0.1)");
  }
  if (!(tolerance >= 0 && tolerance < 0.1)) {
    throw std::invalid_argument("disc visibility: tolerance " + std::to_string(tolerance) + " m must be in [0, 0.1)");
  }
  if (table_below_base && !std::isfinite(*table_below_base)) {
    throw std::invalid_argument("disc visibility: table_below_base must be finite");
  }
}

std::vector<double> PredictDiscVisibility(const arm::ArmGeometry& geometry, const arm::ArmShape& shape,
                                          const arm::JointAngles& q, const common::RigidTransform& X_CB,
                                          const DiscVisibilityConfig& config, std::vector<std::string>* hidden_by) {
  config.Validate();
  if (hidden_by) hidden_by->clear();
  const arm::LinkPosesT<double> links = arm::LinkPoses(geometry, q.base, q.shoulder, q.elbow, q.wrist);
  const arm::ArmPoints points = arm::ForwardKinematics(geometry, q);
  const Vector3 o_B = X_CB.inverse().translation();  // the camera's centre in B
  // Every disc faces along the arm plane's normal n, the links' common y axis.
  const Vector3 n = links.R_BL[static_cast<int>(arm::ShapeLink::kTurret)].col(1);
  const Vector3 e1 = common::AnyOrthogonal(n), e2 = n.cross(e1);
  const double r = 0.5 * geometry.target_diameter;
  const int count = geometry.tool_target ? arm::kTargetCount : arm::kTargetCount - 1;
  std::vector<double> out;
  for (int k = 0; k < count; ++k) {
    const Vector3 c = *points.target(static_cast<arm::Target>(k));
    if (hidden_by) hidden_by->emplace_back();
    if (n.dot(o_B - c) <= 0) {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    // Hidden sample points per part (the last entry: the table).
    std::vector<int> hides(shape.parts.size() + 1, 0);
    int seen = 0, all = 0;
    for (int ring = 1; ring <= config.rings; ++ring) {
      const int on_ring = 8 * ring;
      const double rho = (0.97 * r + config.edge_margin) * ring / config.rings;
      for (int j = 0; j < on_ring; ++j) {
        const double phi = 2 * common::kPi * (j + 0.5 * ring) / on_ring;
        const Vector3 p = c + rho * (std::cos(phi) * e1 + std::sin(phi) * e2);
        const Vector3 to = p - o_B;
        const double distance = to.norm();
        ++all;
        const Vector3 d = to / distance;
        if (config.table_below_base && o_B.z() > -*config.table_below_base && p.z() < -*config.table_below_base &&
            (-*config.table_below_base - o_B.z()) / d.z() < distance - config.tolerance) {
          ++hides.back();  // behind the table's top
          continue;
        }
        bool hidden = false;
        for (std::size_t i = 0; i < shape.parts.size() && !hidden; ++i) {
          if (arm::PartRayHit(shape.parts[i], links, o_B, d) < distance - config.tolerance) hidden = true, ++hides[i];
        }
        seen += !hidden;
      }
    }
    out.push_back(static_cast<double>(seen) / all);
    const auto most = std::max_element(hides.begin(), hides.end());
    if (hidden_by && *most > 0) {
      const std::size_t i = static_cast<std::size_t>(most - hides.begin());
      hidden_by->back() = i < shape.parts.size() ? shape.parts[i].name : "table";
    }
  }
  return out;
}

std::vector<double> PredictDiscVisibility(const arm::ArmModel& arm, const arm::ArmShape& shape,
                                          const arm::PulseWidths& pulses, const common::RigidTransform& X_CB,
                                          const DiscVisibilityConfig& config, std::vector<std::string>* hidden_by) {
  DiscVisibilityConfig with_table = config;
  if (!with_table.table_below_base) with_table.table_below_base = arm.workspace.table_below_base;
  return PredictDiscVisibility(arm.geometry, shape, arm::AnglesFromPulses(arm, pulses), X_CB, with_table, hidden_by);
}

}  // namespace tofarm::targets
