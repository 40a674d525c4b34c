#include "tofarm/sim/analytic_caster.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace tofarm::sim {

using common::Vector3;

namespace {

Vector3 UnitNormal(const Vector3& n, const char* what) {
  if (!(n.norm() > 1e-12)) {
    throw std::invalid_argument(std::string("AnalyticCaster: ") + what + ": zero normal");
  }
  return n.normalized();
}

}  // namespace

void AnalyticCaster::AddPlane(const Vector3& point_W, const Vector3& normal_W, Material material) {
  Surface s{Surface::Shape::kPlane,
            point_W,
            UnitNormal(normal_W, "plane"),
            Vector3::Zero(),
            Vector3::Zero(),
            0,
            0,
            0,
            material};
  s.offset = s.normal.dot(s.center);
  surfaces_.push_back(s);
}

void AnalyticCaster::AddRectangle(const Vector3& center_W, const Vector3& normal_W,
                                  const Vector3& u_W, double half_u, double half_v,
                                  Material material) {
  const Vector3 n = UnitNormal(normal_W, "rectangle");
  const Vector3 u = u_W - u_W.dot(n) * n;
  if (!(u.norm() > 1e-12)) {
    throw std::invalid_argument("AnalyticCaster: rectangle: u is parallel to the normal");
  }
  if (!(half_u > 0) || !(half_v > 0)) {
    throw std::invalid_argument("AnalyticCaster: rectangle: half sizes must be > 0");
  }
  const Vector3 uu = u.normalized();
  surfaces_.push_back({Surface::Shape::kRectangle, center_W, n, uu, n.cross(uu), half_u, half_v, 0,
                       material, n.dot(center_W)});
}

void AnalyticCaster::AddDisc(const Vector3& center_W, const Vector3& normal_W, double radius,
                             Material material) {
  if (!(radius > 0)) throw std::invalid_argument("AnalyticCaster: disc: radius must be > 0");
  const Vector3 n = UnitNormal(normal_W, "disc");
  surfaces_.push_back({Surface::Shape::kDisc, center_W, n, Vector3::Zero(), Vector3::Zero(), 0, 0,
                       radius, material, n.dot(center_W)});
}

std::optional<RayHit> AnalyticCaster::Cast(const Vector3& origin_W,
                                           const Vector3& direction_W) const {
  constexpr double kMinDistance = 1e-9;
  double best = std::numeric_limits<double>::infinity();
  const Surface* best_surface = nullptr;
  double best_denominator = 0;
  for (const Surface& s : surfaces_) {
    // t = numerator / denominator; test t in (kMinDistance, best) without dividing first.
    const double denominator = s.normal.dot(direction_W);
    const double numerator = s.offset - s.normal.dot(origin_W);
    if (denominator > 1e-12) {
      if (!(numerator > kMinDistance * denominator) || !(numerator < best * denominator)) continue;
    } else if (denominator < -1e-12) {
      if (!(numerator < kMinDistance * denominator) || !(numerator > best * denominator)) continue;
    } else {
      continue;
    }
    const double t = numerator / denominator;
    if (s.shape != Surface::Shape::kPlane) {
      const Vector3 d = origin_W + t * direction_W - s.center;
      if (s.shape == Surface::Shape::kDisc) {
        if (d.squaredNorm() > s.radius * s.radius) continue;
      } else if (std::abs(d.dot(s.u)) > s.half_u || std::abs(d.dot(s.v)) > s.half_v) {
        continue;
      }
    }
    best = t;
    best_surface = &s;
    best_denominator = denominator;
  }
  if (best_surface == nullptr) return std::nullopt;
  RayHit hit;
  hit.distance = best;
  hit.normal_W = best_denominator < 0 ? best_surface->normal : Vector3(-best_surface->normal);
  hit.material = best_surface->material;
  return hit;
}

}  // namespace tofarm::sim
