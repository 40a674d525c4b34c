#pragma once
/// Geometry aliases shared by every module. Poses follow the monogram notation
/// of docs/notation.md: `X_AB` is frame B's pose in frame A, p_A = X_AB * p_B.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tofarm::common {

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
/// A rigid transform (rotation + translation, metres).
using RigidTransform = Eigen::Isometry3d;

/// Builds a rigid transform from a rotation matrix and a translation in metres.
inline RigidTransform MakeTransform(const Matrix3& R, const Vector3& p) {
  RigidTransform X = RigidTransform::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

/// A unit vector orthogonal to `v` (which need not be normalised, but must be non-zero).
inline Vector3 AnyOrthogonal(const Vector3& v) {
  const Vector3 a = std::abs(v.x()) < 0.9 * v.norm() ? Vector3::UnitX() : Vector3::UnitY();
  return v.cross(a).normalized();
}

}  // namespace tofarm::common
