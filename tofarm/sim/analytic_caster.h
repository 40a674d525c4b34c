#pragma once
/// A RayCaster over a few analytic surfaces (planes, rectangles, discs): exact, fast and free
/// of MuJoCo, for tests and benchmarks of the ToF sensor simulator and of code that consumes
/// its frames. All positions in the world frame W, metres.

#include <optional>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/sim/ray_caster.h"

namespace tofarm::sim {

class AnalyticCaster : public RayCaster {
 public:
  /// An infinite plane through `point_W` with normal `normal_W` (normalised here; both sides
  /// are hit). Throws std::invalid_argument when the normal is zero.
  void AddPlane(const common::Vector3& point_W, const common::Vector3& normal_W, Material material);
  /// A rectangle centred at `center_W` with normal `normal_W`, spanning ±half_u along
  /// `u_W` (projected to be orthogonal to the normal) and ±half_v along normal × u. Throws
  /// std::invalid_argument when the normal is zero, u is parallel to it or a size is <= 0.
  void AddRectangle(const common::Vector3& center_W, const common::Vector3& normal_W,
                    const common::Vector3& u_W, double half_u, double half_v, Material material);
  /// A flat disc of radius `radius` centred at `center_W` with normal `normal_W`.
  void AddDisc(const common::Vector3& center_W, const common::Vector3& normal_W, double radius,
               Material material);

  /// Nearest hit in front of the origin; the normal faces the ray's origin.
  std::optional<RayHit> Cast(const common::Vector3& origin_W,
                             const common::Vector3& direction_W) const override;

  int surface_count() const { return static_cast<int>(surfaces_.size()); }

 private:
  struct Surface {
    enum class Shape { kPlane, kRectangle, kDisc } shape;
    common::Vector3 center, normal, u, v;
    double half_u = 0, half_v = 0, radius = 0;
    Material material;
    double offset = 0;  // normal · center
  };
  std::vector<Surface> surfaces_;
};

}  // namespace tofarm::sim
