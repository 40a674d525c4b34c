#pragma once
/// The arm's solid shape: boxes and cylinders fixed to the arm's links, shared by the
/// simulator (which builds its geoms from it) and the markerless calibration (which fits the
/// shape to point clouds). One description, two users: the fit's model and the simulated
/// arm are the same function of the arm's geometry, and a study perturbs one of them to
/// test the fit against a shape it does not know exactly.
///
/// Link frames (the simulator's bodies): kBase is B itself; kTurret is B turned by the base
/// yaw about z_B; kUpperArm is the turret turned about −y by the shoulder angle (its x axis
/// along shoulder→elbow); kForearm sits at L1 along the upper arm's x, turned about −y by
/// the elbow angle; kHand sits at L2 along the forearm's x, turned about −y by the wrist
/// angle (its x axis along the gripper). y of every link is the arm plane's normal n, the
/// side the target discs face. Lengths are metres, angles radians.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/geometry.h"

namespace tofarm::arm {

/// The rigid bodies of the arm that carry shape.
enum class ShapeLink { kBase = 0, kTurret = 1, kUpperArm = 2, kForearm = 3, kHand = 4 };
inline constexpr int kShapeLinkCount = 5;

/// One solid: a box (half extents along its local axes) or a cylinder (local z axis).
struct ShapePrimitive {
  enum class Kind { kBox, kCylinder };
  std::string name;
  ShapeLink link = ShapeLink::kBase;
  Kind kind = Kind::kBox;
  common::Vector3 centre = common::Vector3::Zero();     ///< in the link's frame, m
  common::Matrix3 R_LP = common::Matrix3::Identity();  ///< the solid's axes in the link's frame
  /// Box: half extents along x, y, z. Cylinder: (radius, radius, half length). m.
  common::Vector3 half = common::Vector3::Zero();
};

/// Which shape the arm has: today's coarse boxes, or the AL5D's parts (Al5dShape).
enum class ShapeKind { kBoxes, kAl5d };
/// "boxes", "al5d".
std::string_view ShapeKindName(ShapeKind kind);
/// The kind ShapeKindName names; nullopt for any other text.
std::optional<ShapeKind> ShapeKindFromName(std::string_view name);

struct ArmShape {
  std::vector<ShapePrimitive> parts;
};

/// The AL5D's parts from its dimensions, for the links of `geometry`, the base housing
/// reaching down to `table_below_base` below B (nothing below the turret when it is not
/// positive), the fingers at `finger_opening` apart (m, the gap between the pads) and
/// reaching 10 mm beyond the tool centre point. Dimensions and their sources or
/// assumptions: docs/scene.md ("The arm's shape"). The parts stay within 40 mm of the
/// arm's centre plane, behind the target discs (44 mm out).
ArmShape Al5dShape(const ArmGeometry& geometry, double table_below_base, double finger_opening);

/// The simulator's default arm ("boxes"): a cylindrical base housing down to
/// `table_below_base` below B (none when it is not below the turret), the turret plate, a box
/// for each servo case and link and the palm, and the finger plates at `finger_opening` apart
/// (none when negative; the simulator's pads, 1 mm proud of the plates, are left out). The
/// parts within 40 mm of the arm's centre plane but the housing (47 mm radius) and the turret
/// plate (45 mm), which reach past the discs' plane (44 mm out).
ArmShape BoxesShape(const ArmGeometry& geometry, double table_below_base, double finger_opening);

/// BoxesShape or Al5dShape by `kind`.
ArmShape MakeArmShape(ShapeKind kind, const ArmGeometry& geometry, double table_below_base, double finger_opening);
/// The shape of `kind` for `model`'s geometry, the base housing down to its
/// workspace.table_below_base (none when the workspace has no table) and no fingers (they move
/// with the gripper): the shape that predicts which discs the arm hides
/// (targets::PredictDiscVisibility).
ArmShape MakeArmShape(ShapeKind kind, const ArmModel& model);

/// Pose of each link's frame in B for joint angles q (rad): R_BL and p_BL, indexed by
/// ShapeLink. Templated on the scalar for the fit's residuals (Ceres Jets).
template <typename T>
struct LinkPosesT {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  std::array<Mat3, kShapeLinkCount> R_BL;
  std::array<Vec3, kShapeLinkCount> p_BL;
};

namespace arm_shape_detail {
// Rotation about −y by a (a positive angle lifts x towards z), then about z by yaw.
template <typename T>
Eigen::Matrix<T, 3, 3> PitchDown(const T& a) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> R;
  const T c = cos(a), s = sin(a);
  R << c, T(0), -s, T(0), T(1), T(0), s, T(0), c;
  return R;
}
}  // namespace arm_shape_detail

template <typename T>
LinkPosesT<T> LinkPoses(const ArmGeometry& g, const T& base, const T& shoulder, const T& elbow,
                        const T& wrist) {
  using std::cos;
  using std::sin;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  LinkPosesT<T> p;
  Mat3 Rz;
  const T c = cos(base), s = sin(base);
  Rz << c, -s, T(0), s, c, T(0), T(0), T(0), T(1);
  p.R_BL[0] = Mat3::Identity();
  p.p_BL[0] = Vec3::Zero();
  p.R_BL[1] = Rz;
  p.p_BL[1] = Vec3::Zero();
  p.R_BL[2] = Rz * arm_shape_detail::PitchDown(shoulder);
  p.p_BL[2] = Vec3::Zero();
  p.R_BL[3] = p.R_BL[2] * arm_shape_detail::PitchDown(elbow);
  p.p_BL[3] = p.p_BL[2] + p.R_BL[2].col(0) * T(g.shoulder_elbow);
  p.R_BL[4] = p.R_BL[3] * arm_shape_detail::PitchDown(wrist);
  p.p_BL[4] = p.p_BL[3] + p.R_BL[3].col(0) * T(g.elbow_wrist);
  return p;
}

/// Signed distance (m) from a point to a primitive, the point given in the primitive's own
/// frame: negative inside. Exact for boxes and cylinders; templated for Jets (the gradient
/// is that of the distance wherever the nearest feature is unique).
///
/// `half` replaces prim.half (the markerless fit estimates the parts' sizes); a cylinder
/// uses half.x() as its radius and half.z() as its half length.
template <typename T>
T PrimitiveDistance(const ShapePrimitive& prim, const Eigen::Matrix<T, 3, 1>& p_P, const Eigen::Matrix<T, 3, 1>& half) {
  using std::abs;
  using std::max;
  using std::min;
  using std::sqrt;
  T q[3];
  int n = 0;
  if (prim.kind == ShapePrimitive::Kind::kBox) {
    for (int k = 0; k < 3; ++k) q[k] = abs(p_P[k]) - half[k];
    n = 3;
  } else {
    // sqrt of a sum of squares has no derivative at 0: a point on the axis gets a tiny floor.
    const T r2 = p_P[0] * p_P[0] + p_P[1] * p_P[1] + T(1e-18);
    q[0] = sqrt(r2) - half[0];
    q[1] = abs(p_P[2]) - half[2];
    n = 2;
  }
  int outside = 0;
  T sum(0), only(0), inner = q[0];
  for (int k = 0; k < n; ++k) {
    if (q[k] > T(0)) {
      ++outside;
      sum += q[k] * q[k];
      only = q[k];
    }
    if (q[k] > inner) inner = q[k];
  }
  if (outside == 0) return inner;
  if (outside == 1) return only;
  return sqrt(sum);
}

/// The same with the primitive's own half extents.
template <typename T>
T PrimitiveDistance(const ShapePrimitive& prim, const Eigen::Matrix<T, 3, 1>& p_P) {
  return PrimitiveDistance(prim, p_P, Eigen::Matrix<T, 3, 1>(prim.half.cast<T>()));
}

/// The point p_B's signed distance to one part of the arm posed by `links`, the part's half
/// extents changed by `half_change` (m; a cylinder's radius by x, its half length by z).
template <typename T>
T PartDistance(const ShapePrimitive& prim, const LinkPosesT<T>& links, const Eigen::Matrix<T, 3, 1>& p_B,
               const Eigen::Matrix<T, 3, 1>& half_change) {
  const int l = static_cast<int>(prim.link);
  const Eigen::Matrix<T, 3, 1> p_L = links.R_BL[l].transpose() * (p_B - links.p_BL[l]);
  const Eigen::Matrix<T, 3, 1> p_P = prim.R_LP.transpose().cast<T>() * (p_L - prim.centre.cast<T>());
  return PrimitiveDistance(prim, p_P, Eigen::Matrix<T, 3, 1>(prim.half.cast<T>() + half_change));
}

/// The point p_B's signed distance to one part of the arm posed by `links`.
template <typename T>
T PartDistance(const ShapePrimitive& prim, const LinkPosesT<T>& links, const Eigen::Matrix<T, 3, 1>& p_B) {
  return PartDistance(prim, links, p_B, Eigen::Matrix<T, 3, 1>::Zero().eval());
}

/// The distance along the ray o_B + t·d_B (B, d_B a unit vector) to its first hit on `prim`
/// posed by `links`, m: infinity when it misses, 0 when o_B is inside the part. Exact for boxes
/// (slabs) and cylinders (slab and quadric).
double PartRayHit(const ShapePrimitive& prim, const LinkPosesT<double>& links, const common::Vector3& o_B,
                  const common::Vector3& d_B);

/// The first hit of that ray on any part of `shape` (m; infinity when it misses every part).
double ShapeRayHit(const ArmShape& shape, const LinkPosesT<double>& links, const common::Vector3& o_B,
                   const common::Vector3& d_B);

}  // namespace tofarm::arm
