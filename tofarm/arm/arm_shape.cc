#include "tofarm/arm/arm_shape.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tofarm::arm {
namespace {

using common::Matrix3;
using common::Vector3;

// Dimensions, metres (docs/scene.md, "The arm's shape", gives each one's source or says it is
// an assumption). Servo cases: length along the link × width × height along the output shaft.
constexpr double kHousingRadius = 0.047, kHousingTop = -0.032;
constexpr double kTurretRadius = 0.045, kTurretHalfHeight = 0.003;
const Vector3 kShoulderServoHalf(0.015, 0.0288, 0.033);  // HS-805BB class, 66 × 30 × 57.6 mm
const Vector3 kElbowServoHalf(0.0295, 0.025, 0.0145);    // HS-755HB class, 59 × 29 × 50 mm
const Vector3 kWristServoHalf(0.0203, 0.019, 0.0099);    // HS-645MG class, 40.6 × 19.8 × 37.8 mm
constexpr double kServoShaftFromCentre = 0.010;  // output shaft off the case's centre, along its length
constexpr double kTubeRadius = 0.0095;           // aluminium tube, 19 mm
constexpr double kPlateHalfThickness = 0.0008;   // aluminium brackets, 1.6 mm
constexpr double kPlateHalfSize = 0.021;          // bracket side plates, 42 mm square
constexpr double kShoulderPlateY = 0.0335;       // side plates either side of the shoulder servo
constexpr double kWristPlateY = 0.0215;          // either side of the wrist servo
const Vector3 kGripperBodyHalf(0.012, 0.022, 0.020);  // HS-422 and the gripper's frame
constexpr double kFingerHalfThickness = 0.002, kFingerHalfHeight = 0.010, kPadDepth = 0.001;

// Rotation taking a cylinder's local z to the link's x axis.
Matrix3 AlongX() {
  Matrix3 R;
  R << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  return R;
}

ShapePrimitive Box(std::string name, ShapeLink link, const Vector3& centre, const Vector3& half) {
  return {std::move(name), link, ShapePrimitive::Kind::kBox, centre, Matrix3::Identity(), half};
}

ShapePrimitive Cylinder(std::string name, ShapeLink link, const Vector3& centre, const Matrix3& R,
                        double radius, double half_length) {
  return {std::move(name), link, ShapePrimitive::Kind::kCylinder, centre, R,
          Vector3(radius, radius, half_length)};
}

// The fixed base housing down to the table, and the turret plate on it (both shapes' own).
void AddHousingAndTurret(std::vector<ShapePrimitive>& p, double table_below_base) {
  const double bottom = -table_below_base;
  if (bottom < kHousingTop - 0.002) {
    p.push_back(Cylinder("base_housing", ShapeLink::kBase, {0, 0, (bottom + kHousingTop) / 2},
                         Matrix3::Identity(), kHousingRadius, (kHousingTop - bottom) / 2));
  }
  p.push_back(Cylinder("turret_plate", ShapeLink::kTurret, {0, 0, kHousingTop + kTurretHalfHeight},
                       Matrix3::Identity(), kTurretRadius, kTurretHalfHeight));
}

}  // namespace

std::string_view ShapeKindName(ShapeKind kind) { return kind == ShapeKind::kAl5d ? "al5d" : "boxes"; }

std::optional<ShapeKind> ShapeKindFromName(std::string_view name) {
  for (const ShapeKind kind : {ShapeKind::kBoxes, ShapeKind::kAl5d}) {
    if (name == ShapeKindName(kind)) return kind;
  }
  return std::nullopt;
}

ArmShape Al5dShape(const ArmGeometry& g, double table_below_base, double finger_opening) {
  const double L1 = g.shoulder_elbow, L2 = g.elbow_wrist, L3 = g.wrist_tool;
  ArmShape s;
  auto& p = s.parts;
  AddHousingAndTurret(p, table_below_base);
  // The shoulder servo stands upright in the turret, its shaft on the shoulder axis.
  p.push_back(Box("shoulder_servo", ShapeLink::kTurret, {0, 0, -kServoShaftFromCentre}, kShoulderServoHalf));
  // Upper arm: bracket side plates at the shoulder and the elbow, the tube between them;
  // the elbow servo rides on the upper arm's end, its shaft on the elbow axis.
  for (const int side : {+1, -1}) {
    const std::string tag = side > 0 ? "_left" : "_right";
    p.push_back(Box("shoulder_bracket" + tag, ShapeLink::kUpperArm, {0.004, side * kShoulderPlateY, 0},
                    {kPlateHalfSize, kPlateHalfThickness, kPlateHalfSize}));
  }
  const double tube1_start = 0.022, tube1_end = L1 - 0.030;
  p.push_back(Cylinder("upper_arm_tube", ShapeLink::kUpperArm, {(tube1_start + tube1_end) / 2, 0, 0}, AlongX(),
                       kTubeRadius, (tube1_end - tube1_start) / 2));
  p.push_back(Box("elbow_servo", ShapeLink::kUpperArm, {L1 - kServoShaftFromCentre, 0, 0}, kElbowServoHalf));
  // Forearm: a hub on the elbow servo's horn, the tube, and the wrist servo with its bracket.
  p.push_back(Cylinder("elbow_hub", ShapeLink::kForearm, {0, kElbowServoHalf.y() + 0.003, 0}, [] {
                         Matrix3 R;  // local z along the link's y
                         R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
                         return R;
                       }(), 0.012, 0.003));
  const double tube2_start = 0.020, tube2_end = L2 - 0.030;
  p.push_back(Cylinder("forearm_tube", ShapeLink::kForearm, {(tube2_start + tube2_end) / 2, 0, 0}, AlongX(),
                       kTubeRadius, (tube2_end - tube2_start) / 2));
  p.push_back(Box("wrist_servo", ShapeLink::kForearm, {L2 - kServoShaftFromCentre, 0, 0}, kWristServoHalf));
  for (const int side : {+1, -1}) {
    const std::string tag = side > 0 ? "_left" : "_right";
    p.push_back(Box("wrist_bracket" + tag, ShapeLink::kHand, {0.006, side * kWristPlateY, 0},
                    {0.016, kPlateHalfThickness, 0.016}));
  }
  // Hand: the bracket's web, the gripper body with its servo, and the fingers.
  const double palm_end = std::max(0.03, L3 - 0.04);
  p.push_back(Box("wrist_web", ShapeLink::kHand, {0.024, 0, 0}, {0.003, kWristPlateY, 0.016}));
  p.push_back(Box("gripper_body", ShapeLink::kHand, {palm_end - kGripperBodyHalf.x(), 0, 0}, kGripperBodyHalf));
  if (finger_opening >= 0) {
    const double len = L3 + 0.01 - palm_end;
    for (const int side : {+1, -1}) {
      const std::string tag = side > 0 ? "_left" : "_right";
      p.push_back(Box("finger" + tag, ShapeLink::kHand,
                      {palm_end + len / 2, side * (finger_opening / 2 + kPadDepth + kFingerHalfThickness), 0},
                      {len / 2, kFingerHalfThickness, kFingerHalfHeight}));
    }
  }
  return s;
}

ArmShape BoxesShape(const ArmGeometry& g, double table_below_base, double finger_opening) {
  // The simulator's own dimensions (sim/world.cc built these boxes itself until 2026-12-24);
  // its finger plates are 4 mm thick behind 1 mm pads, as the AL5D's fingers here.
  const double L1 = g.shoulder_elbow, L2 = g.elbow_wrist, L3 = g.wrist_tool;
  ArmShape s;
  auto& p = s.parts;
  AddHousingAndTurret(p, table_below_base);
  p.push_back(Box("shoulder_servo", ShapeLink::kTurret, {0, 0, -0.003}, {0.022, 0.034, 0.026}));
  p.push_back(Box("upper_arm_link", ShapeLink::kUpperArm, {L1 / 2, 0, 0}, {L1 / 2, 0.026, 0.008}));
  p.push_back(Box("elbow_servo", ShapeLink::kForearm, {0, 0, 0}, {0.02, 0.03, 0.02}));
  p.push_back(Box("forearm_link", ShapeLink::kForearm, {L2 / 2, 0, 0}, {L2 / 2, 0.014, 0.009}));
  p.push_back(Box("wrist_servo", ShapeLink::kHand, {0, 0, 0}, {0.018, 0.025, 0.018}));
  const double palm_end = std::max(0.03, L3 - 0.04);
  p.push_back(Box("palm", ShapeLink::kHand, {palm_end / 2, 0, 0}, {palm_end / 2, 0.022, 0.012}));
  if (finger_opening >= 0) {
    const double len = L3 + 0.01 - palm_end;
    for (const int side : {+1, -1}) {
      p.push_back(Box(side > 0 ? "finger_left" : "finger_right", ShapeLink::kHand,
                      {palm_end + len / 2, side * (finger_opening / 2 + kPadDepth + kFingerHalfThickness), 0},
                      {len / 2, kFingerHalfThickness, kFingerHalfHeight}));
    }
  }
  return s;
}

ArmShape MakeArmShape(ShapeKind kind, const ArmGeometry& g, double table_below_base, double finger_opening) {
  return kind == ShapeKind::kAl5d ? Al5dShape(g, table_below_base, finger_opening)
                                  : BoxesShape(g, table_below_base, finger_opening);
}

ArmShape MakeArmShape(ShapeKind kind, const ArmModel& model) {
  return MakeArmShape(kind, model.geometry, model.workspace.table_below_base.value_or(0), -1);
}

double PartRayHit(const ShapePrimitive& prim, const LinkPosesT<double>& links, const Vector3& o_B,
                  const Vector3& d_B) {
  const std::size_t l = static_cast<std::size_t>(prim.link);
  const Matrix3 R_BP = links.R_BL[l] * prim.R_LP;
  const Vector3 o = R_BP.transpose() * (o_B - links.p_BL[l] - links.R_BL[l] * prim.centre);
  const Vector3 d = R_BP.transpose() * d_B;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double near = -kInf, far = kInf;
  // One slab |o_k + t d_k| <= h narrows [near, far].
  auto slab = [&](double o_k, double d_k, double h) {
    if (std::abs(d_k) < 1e-15) return std::abs(o_k) <= h;
    double t0 = (-h - o_k) / d_k, t1 = (h - o_k) / d_k;
    if (t0 > t1) std::swap(t0, t1);
    near = std::max(near, t0), far = std::min(far, t1);
    return near <= far;
  };
  if (prim.kind == ShapePrimitive::Kind::kBox) {
    for (int k = 0; k < 3; ++k) {
      if (!slab(o[k], d[k], prim.half[k])) return kInf;
    }
  } else {
    if (!slab(o.z(), d.z(), prim.half.z())) return kInf;
    // (o_x + t d_x)² + (o_y + t d_y)² <= r²
    const double a = d.x() * d.x() + d.y() * d.y(), b = o.x() * d.x() + o.y() * d.y();
    const double c = o.x() * o.x() + o.y() * o.y() - prim.half.x() * prim.half.x();
    if (a < 1e-15) {
      if (c > 0) return kInf;
    } else {
      const double disc = b * b - a * c;
      if (disc < 0) return kInf;
      const double s = std::sqrt(disc);
      near = std::max(near, (-b - s) / a), far = std::min(far, (-b + s) / a);
      if (near > far) return kInf;
    }
  }
  return far > 0 ? std::max(near, 0.0) : kInf;
}

double ShapeRayHit(const ArmShape& shape, const LinkPosesT<double>& links, const Vector3& o_B, const Vector3& d_B) {
  double best = std::numeric_limits<double>::infinity();
  for (const ShapePrimitive& prim : shape.parts) best = std::min(best, PartRayHit(prim, links, o_B, d_B));
  return best;
}

}  // namespace tofarm::arm
