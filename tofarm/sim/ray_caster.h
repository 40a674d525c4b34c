#pragma once
/// What the ToF sensor simulator needs from a world: cast a ray, get the first hit.
/// The MuJoCo world implements it; tests may implement it analytically.

#include <optional>

#include "tofarm/common/geometry.h"

namespace tofarm::sim {

/// How a surface returns the camera's light.
struct Material {
  enum class Kind { kLambertian, kRetroReflective };
  Kind kind = Kind::kLambertian;
  /// Lambertian albedo in [0, 1]; for retro-reflective sheeting its gain relative to a white
  /// Lambertian surface at normal entrance (the falloff with entrance angle is the sensor's
  /// configured curve).
  double reflectivity = 0.5;
};

struct RayHit {
  double distance = 0;       ///< along the unit ray, m
  common::Vector3 normal_W;  ///< unit surface normal facing the ray's origin
  Material material;
};

class RayCaster {
 public:
  virtual ~RayCaster() = default;
  /// First hit along the ray from `origin_W` in unit direction `direction_W` (world frame),
  /// nullopt when it escapes.
  virtual std::optional<RayHit> Cast(const common::Vector3& origin_W,
                                     const common::Vector3& direction_W) const = 0;
};

}  // namespace tofarm::sim
