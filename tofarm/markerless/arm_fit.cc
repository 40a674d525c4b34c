#include "tofarm/markerless/arm_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tofarm/common/units.h"

namespace tofarm::markerless {
namespace {

using common::Matrix3;
using common::RigidTransform;
using common::Vector3;

// Parameters: X_CB = (exp(omega) · R0, t); servo block j = {gain_deg_per_us, offset_deg}.
// Each part's half-extent change (m), half_change[part].
struct Parameters {
  double omega[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};
  double servo[arm::kKinematicJointCount][2] = {};
  std::vector<std::array<double, 3>> half_change;
};

RigidTransform CurrentX_CB(const Parameters& p, const Matrix3& R0) {
  const Vector3 omega(p.omega[0], p.omega[1], p.omega[2]);
  const double angle = omega.norm();
  const Matrix3 dR = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Matrix3::Identity();
  return common::MakeTransform(dR * R0, Vector3(p.t[0], p.t[1], p.t[2]));
}

arm::ArmModel CurrentArm(const Parameters& p, const arm::ArmModel& nominal) {
  arm::ArmModel a = nominal;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    a.servos[j].gain_deg_per_us = p.servo[j][0];
    a.servos[j].offset_deg = p.servo[j][1];
  }
  return a;
}

// The scalar part of a Jet, or the double itself.
inline double Value(double x) { return x; }
template <int N>
double Value(const ceres::Jet<double, N>& x) {
  return x.a;
}

// p_C in B under the parameters: R0ᵀ exp(omega)ᵀ (p_C − t).
template <typename T>
Eigen::Matrix<T, 3, 1> ToB(const T* omega, const T* t, const Matrix3& R0, const Eigen::Matrix<T, 3, 1>& p_C) {
  const T d[3] = {p_C[0] - t[0], p_C[1] - t[1], p_C[2] - t[2]};
  const T minus[3] = {-omega[0], -omega[1], -omega[2]};
  T q[3];
  ceres::AngleAxisRotatePoint(minus, d, q);  // exp(omega)ᵀ (p_C − t)
  Eigen::Matrix<T, 3, 1> p_B;
  for (int i = 0; i < 3; ++i) p_B[i] = T(R0(0, i)) * q[0] + T(R0(1, i)) * q[1] + T(R0(2, i)) * q[2];
  return p_B;
}

// The links posed at `pulses` through the servo blocks s0..s3 ({gain, offset}).
template <typename T>
arm::LinkPosesT<T> PosedLinks(const arm::ArmGeometry& geometry, const arm::PulseWidths& pulses, const T* s0,
                              const T* s1, const T* s2, const T* s3) {
  auto angle = [&](const T* s, arm::Joint j) { return arm::JointAngleFromPulse(s[0], s[1], pulses[static_cast<int>(j)]); };
  return arm::LinkPoses(geometry, angle(s0, arm::Joint::kBase), angle(s1, arm::Joint::kShoulder),
                        angle(s2, arm::Joint::kElbow), angle(s3, arm::Joint::kWrist));
}

// One point's distance to the part it was matched with, mm.
struct PointResidual {
  PointResidual(const Vector3& p, const arm::PulseWidths& pulses, const arm::ShapePrimitive& prim,
                const Matrix3& R0, const arm::ArmGeometry& g)
      : p_C(p), pulses(pulses), prim(prim), R0(R0), geometry(g) {}

  template <typename T>
  bool operator()(const T* omega, const T* t, const T* s0, const T* s1, const T* s2, const T* s3, const T* dh,
                  T* residual) const {
    using Vec3T = Eigen::Matrix<T, 3, 1>;
    const Vec3T p_B = ToB(omega, t, R0, Vec3T(p_C.cast<T>()));
    const arm::LinkPosesT<T> links = PosedLinks(geometry, pulses, s0, s1, s2, s3);
    residual[0] = arm::PartDistance(prim, links, p_B, Vec3T(dh[0], dh[1], dh[2])) * T(1e3);
    return true;
  }

  Vector3 p_C;
  arm::PulseWidths pulses;
  const arm::ShapePrimitive& prim;
  Matrix3 R0;
  const arm::ArmGeometry& geometry;
};

// The smallest signed distance to `prim` (posed by `links`, half extents changed by `dh`) of
// the points o_B + s·d_B with s in [lo, hi] (m), and that s in `s_min`. Golden-section search:
// a convex part's signed distance is convex along a line. Stops once a value is below `stop`.
double RayApproach(const arm::ShapePrimitive& prim, const arm::LinkPosesT<double>& links, const Vector3& o_B,
                   const Vector3& d_B, double lo, double hi, const Vector3& dh, double stop, double* s_min) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  auto f = [&](double s) { return arm::PartDistance(prim, links, Vector3(o_B + s * d_B), dh); };
  double a = lo, b = hi;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int k = 0; k < 40 && std::min(fc, fd) > stop && b - a > 1e-7; ++k) {
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - g * (b - a), fc = f(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + g * (b - a), fd = f(d);
    }
  }
  if (s_min) *s_min = fc < fd ? c : d;
  return std::min(fc, fd);
}

// A mixed pixel's ray residual (ArmFitConfig::ray_step_mm), mm: the closest approach to its
// part of its ray's segment [r − front, r + back] (r the measured range), less the
// pixel's half footprint there (`tolerance_per_m` × range), 0 when the ray comes within it.
// The approach's range s* is found on the current estimate's values (RayApproach); at an
// interior minimum the distance's derivative along the ray is 0, so the distance at the fixed
// s* carries the right gradient (at a segment end s* is fixed by the data).
struct RayResidual {
  RayResidual(const Vector3& p, const arm::PulseWidths& pulses, const arm::ShapePrimitive& prim, const Matrix3& R0,
              const arm::ArmGeometry& g, double front, double back, double tolerance_per_m, double weight)
      : u_C(p.normalized()), range(p.norm()), pulses(pulses), prim(prim), R0(R0), geometry(g),
        front(front), back(back), tolerance_per_m(tolerance_per_m), weight(weight) {}

  template <typename T>
  bool operator()(const T* omega, const T* t, const T* s0, const T* s1, const T* s2, const T* s3, const T* dh,
                  T* residual) const {
    using Vec3T = Eigen::Matrix<T, 3, 1>;
    // The current estimate's values.
    double v[3][3], sv[4][2];
    for (int i = 0; i < 3; ++i) v[0][i] = Value(omega[i]), v[1][i] = Value(t[i]), v[2][i] = Value(dh[i]);
    const T* servo[4] = {s0, s1, s2, s3};
    for (int j = 0; j < 4; ++j) sv[j][0] = Value(servo[j][0]), sv[j][1] = Value(servo[j][1]);
    const Vector3 o_B = ToB(v[0], v[1], R0, Vector3(Vector3::Zero()));
    const Vector3 d_B = ToB(v[0], v[1], R0, u_C) - o_B;
    const arm::LinkPosesT<double> links_v = PosedLinks(geometry, pulses, sv[0], sv[1], sv[2], sv[3]);
    const double tolerance = tolerance_per_m * range;
    double s = range;
    const double approach = RayApproach(prim, links_v, o_B, d_B, range - front, range + back,
                                        Vector3(v[2][0], v[2][1], v[2][2]), tolerance, &s);
    if (approach <= tolerance) {
      residual[0] = T(0);
      return true;
    }
    const Vec3T p_B = ToB(omega, t, R0, Vec3T((s * u_C).cast<T>()));
    const arm::LinkPosesT<T> links = PosedLinks(geometry, pulses, s0, s1, s2, s3);
    residual[0] = (arm::PartDistance(prim, links, p_B, Vec3T(dh[0], dh[1], dh[2])) - T(tolerance)) * T(1e3 * weight);
    return true;
  }

  Vector3 u_C;
  double range;
  arm::PulseWidths pulses;
  const arm::ShapePrimitive& prim;
  Matrix3 R0;
  const arm::ArmGeometry& geometry;
  double front, back, tolerance_per_m, weight;
};

// The size prior of one part: its half-extent change (m) over its 1σ, times the points' σ.
struct SizePrior {
  explicit SizePrior(double weight_per_m) : weight_per_m(weight_per_m) {}
  template <typename T>
  bool operator()(const T* dh, T* residual) const {
    for (int k = 0; k < 3; ++k) residual[k] = dh[k] * T(weight_per_m);
    return true;
  }
  double weight_per_m;
};

// `shape` with the parts' half extents changed by p's.
arm::ArmShape CurrentShape(const Parameters& p, const arm::ArmShape& shape) {
  arm::ArmShape out = shape;
  for (std::size_t s = 0; s < out.parts.size(); ++s) {
    arm::ShapePrimitive& part = out.parts[s];
    for (int k = 0; k < 3; ++k) part.half[k] += p.half_change[s][static_cast<std::size_t>(k)];
    if (part.kind == arm::ShapePrimitive::Kind::kCylinder) part.half.y() = part.half.x();
  }
  return out;
}

// A point chosen for a round: pose, point, nearest part.
struct Match {
  int pose, point, part;
  bool ray = false;  ///< fitted by its ray (RayResidual), not its position
};

// The signed distance from p_B to the nearest of the shape's parts posed at `links` (m), and
// that part's index in `part` (when given).
double NearestPart(const arm::ArmShape& shape, const arm::LinkPosesT<double>& links, const Vector3& p_B, int* part) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < shape.parts.size(); ++s) {
    const double d = arm::PartDistance(shape.parts[s], links, p_B);
    if (d < best) {
      best = d;
      if (part) *part = static_cast<int>(s);
    }
  }
  return best;
}

// The links of `a` at `pulses`.
arm::LinkPosesT<double> Links(const arm::ArmModel& a, const arm::PulseWidths& pulses) {
  const arm::JointAngles q = arm::AnglesFromPulses(a, pulses);
  return arm::LinkPoses(a.geometry, q.base, q.shoulder, q.elbow, q.wrist);
}

using arm::ShapeRayHit;

// Whether the pixel whose ray passes through p_C (camera at C's origin) sees the posed model's
// outline: of the rays `reach_px` pixels to either side along u and v (focal length
// `focal_px`, distortion neglected) and the pixel's own, one misses the model, or along u or v
// their hits' ranges are not in line (second difference over `depth_step`, m: a face of the
// model in front of another; a tilted face or a box's convex edge stays in line).
// `centre_hit` (when given): the pixel's own ray's hit range (m, infinity when it misses).
bool NearOutline(const arm::ArmShape& shape, const arm::LinkPosesT<double>& links, const RigidTransform& X_BC,
                 const Vector3& p_C, double reach_px, double focal_px, double depth_step, double* centre_hit = nullptr) {
  const Vector3 o_B = X_BC.translation();
  const Vector3 m = p_C / p_C.z();  // normalised image coordinates (z = 1)
  const double s = reach_px / focal_px;
  auto hit = [&](double du, double dv) {
    return ShapeRayHit(shape, links, o_B, X_BC.linear() * Vector3(m.x() + du, m.y() + dv, 1).normalized());
  };
  const double centre = hit(0, 0);
  if (centre_hit) *centre_hit = centre;
  if (!std::isfinite(centre)) return true;
  for (const auto& [du, dv] : {std::pair{s, 0.0}, std::pair{0.0, s}}) {
    const double a = hit(du, dv);
    if (!std::isfinite(a)) return true;
    const double b = hit(-du, -dv);
    if (!std::isfinite(b) || std::abs(a + b - 2 * centre) > depth_step) return true;
  }
  return false;
}

// The points of every pose that pass the gates for the arm at `X_CB` with maps `a`, at most
// max_points_per_pose a pose (every k-th of the gated ones); `cost` (when given) sums each
// gated-or-not point's min(|d|, gate)² over the points inside the reach and above the table.
// With `outline` (config.outline_px > 0), a gated point whose pixel sees the posed model's
// outline (NearOutline) is left out, or with outline_behind_mm only when it lies behind.
std::vector<Match> Select(const std::vector<PoseCloud>& poses, const std::vector<int>& pose_ids, const arm::ArmModel& a,
                          const arm::ArmShape& shape, const RigidTransform& X_CB, const ArmFitConfig& config,
                          double gate, int point_stride, int max_per_pose, double* cost, bool outline = false,
                          bool rays = false) {
  // The model-based tests (the outline, the ray test's ray_behind_mm) run from the second round on.
  const bool ray_behind = rays && outline && config.ray_behind_mm > 0;
  outline = outline && config.outline_px > 0;
  const RigidTransform X_BC = X_CB.inverse();
  const double table_z = -config.table_below_base + common::MmToM(config.table_margin_mm);
  const double reach2 = config.reach * config.reach;
  std::vector<Match> out;
  std::vector<Match> pose_matches;
  for (const int i : pose_ids) {
    const PoseCloud& pc = poses[static_cast<std::size_t>(i)];
    const arm::LinkPosesT<double> links = Links(a, pc.pulses);
    // The discs' centres in B (ArmFitConfig::disc_mask_mm).
    std::vector<Vector3> discs_B;
    if (config.disc_mask_mm > 0) {
      const arm::ArmPoints fk = arm::ForwardKinematics(a.geometry, arm::AnglesFromPulses(a, pc.pulses));
      for (const arm::Target t : arm::kAllTargets) {
        if (const Vector3* c = fk.target(t)) discs_B.push_back(*c);
      }
    }
    const double disc_mask2 = common::MmToM(config.disc_mask_mm) * common::MmToM(config.disc_mask_mm);
    auto on_disc = [&](const Vector3& p_B) {
      for (const Vector3& c : discs_B) {
        if ((p_B - c).squaredNorm() < disc_mask2) return true;
      }
      return false;
    };
    pose_matches.clear();
    for (std::size_t k = 0; k < pc.p_C.size(); k += static_cast<std::size_t>(point_stride)) {
      const Vector3 p_B = X_BC * pc.p_C[k];
      if (p_B.squaredNorm() > reach2 || p_B.z() < table_z || on_disc(p_B)) continue;
      int part = -1;
      const double ad = std::abs(NearestPart(shape, links, p_B, &part));
      if (cost) *cost += std::min(ad, gate) * std::min(ad, gate);
      // Points of the base and the turret are gated here (they would otherwise match a moving
      // part) but do not enter the fit unless asked (ArmFitConfig::fit_base_parts).
      if (ad <= gate && (config.fit_base_parts || shape.parts[static_cast<std::size_t>(part)].link > arm::ShapeLink::kTurret)) {
        double centre_hit = 0;
        const bool near = outline &&
                          (config.outline_hand ||
                           shape.parts[static_cast<std::size_t>(part)].link != arm::ShapeLink::kHand) &&
                          NearOutline(shape, links, X_BC, pc.p_C[k], config.outline_px, config.focal_px,
                                      common::MmToM(config.outline_step_mm), &centre_hit);
        // One-sided (outline_behind_mm > 0): a mix with what lies behind pushes a point back
        // along its ray, never forward.
        if (near && (config.outline_behind_mm == 0 ||
                     (std::isfinite(centre_hit) &&
                      pc.p_C[k].norm() > centre_hit + common::MmToM(config.outline_behind_mm)))) {
          continue;
        }
        pose_matches.push_back({i, static_cast<int>(k), part});
      }
    }
    const std::size_t n = pose_matches.size();
    const std::size_t keep = std::min<std::size_t>(n, static_cast<std::size_t>(max_per_pose));
    for (std::size_t m = 0; m < keep; ++m) {
      Match match = pose_matches[m * n / keep];
      if (rays) {
        const std::size_t k = static_cast<std::size_t>(match.point);
        const Vector3& p_C = pc.p_C[k];
        match.ray = config.ray_step_mm > 0 && k < pc.step_behind.size() &&
                    pc.step_behind[k] > common::MmToM(config.ray_step_mm);
        const Vector3 o_B = X_BC.translation(), d_B = X_BC.linear() * p_C.normalized();
        if (!match.ray && ray_behind) {
          const double hit = ShapeRayHit(shape, links, o_B, d_B);
          match.ray = !std::isfinite(hit) || p_C.norm() > hit + common::MmToM(config.ray_behind_mm);
        }
        if (match.ray) {
          // Its part: the one its ray passes nearest within the gate of its range.
          double best = std::numeric_limits<double>::infinity();
          for (std::size_t s = 0; s < shape.parts.size(); ++s) {
            const double d = RayApproach(shape.parts[s], links, o_B, d_B, p_C.norm() - std::max(gate, common::MmToM(config.ray_front_mm)), p_C.norm() + gate,
                                         Vector3::Zero(), -std::numeric_limits<double>::infinity(), nullptr);
            if (d < best) best = d, match.part = static_cast<int>(s);
          }
          if (!config.fit_base_parts &&
              shape.parts[static_cast<std::size_t>(match.part)].link <= arm::ShapeLink::kTurret) {
            continue;
          }
        }
      }
      out.push_back(match);
    }
  }
  return out;
}

// The RMS of the matched points' distances to the shape of `a` at X_CB (m); `matches` hold
// each pose's points together, as Select gives them.
double MatchesRms(const std::vector<PoseCloud>& poses, const std::vector<Match>& matches, const arm::ArmModel& a,
                  const arm::ArmShape& shape, const RigidTransform& X_CB) {
  const RigidTransform X_BC = X_CB.inverse();
  double sum2 = 0;
  int pose = -1;
  arm::LinkPosesT<double> links;
  for (const Match& m : matches) {
    const PoseCloud& pc = poses[static_cast<std::size_t>(m.pose)];
    if (m.pose != pose) links = Links(a, pc.pulses), pose = m.pose;
    const double d = NearestPart(shape, links, X_BC * pc.p_C[static_cast<std::size_t>(m.point)], nullptr);
    sum2 += d * d;
  }
  return std::sqrt(sum2 / static_cast<double>(matches.size()));
}

}  // namespace

std::vector<Vector3> CloudFromFrame(const tof::Frame& frame, int stride, double max_edge_step,
                                    std::vector<double>* step_behind) {
  if (stride < 1) throw std::invalid_argument("CloudFromFrame: stride must be >= 1");
  if (!(max_edge_step >= 0)) throw std::invalid_argument("CloudFromFrame: max_edge_step must be >= 0");
  const std::size_t n = static_cast<std::size_t>(frame.pixel_count());
  if (frame.x.size() != n || frame.y.size() != n || frame.z.size() != n) {
    throw std::invalid_argument("CloudFromFrame: the frame has no x, y, z images");
  }
  const bool edges = max_edge_step > 0;
  if (edges && frame.distance.size() != n) {
    throw std::invalid_argument("CloudFromFrame: the frame has no distance image for the edge test");
  }
  // A valid pixel flagged saturated is an average's whose other frames saturated: at the edge
  // of a retro-reflective disc, whose light outweighs the arm's and pulls the range to its own.
  auto usable = [&](std::size_t i) {
    return (frame.flags.empty() || (frame.valid(static_cast<int>(i)) && !(frame.flags[i] & tof::kPixelSaturated))) &&
           std::isfinite(frame.x[i]) && std::isfinite(frame.y[i]) && std::isfinite(frame.z[i]);
  };
  // How much farther by `range_of` the pixel lies than its nearest usable 4-neighbour on the
  // image (0: none is nearer).
  auto largest_step = [&](int r, int c, std::size_t i, auto range_of) {
    const int dr[4] = {-1, 1, 0, 0}, dc[4] = {0, 0, -1, 1};
    double most = 0;
    for (int k = 0; k < 4; ++k) {
      const int rr = r + dr[k], cc = c + dc[k];
      if (rr < 0 || rr >= frame.height || cc < 0 || cc >= frame.width) continue;
      const std::size_t j = static_cast<std::size_t>(rr * frame.width + cc);
      if (usable(j) && std::isfinite(range_of(j))) most = std::max(most, range_of(i) - range_of(j));
    }
    return most;
  };
  auto distance = [&](std::size_t i) { return static_cast<double>(frame.distance[i]); };
  auto range = [&](std::size_t i) { return Vector3(frame.x[i], frame.y[i], frame.z[i]).norm(); };
  // Behind a silhouette: a neighbour nearer (by the distance image) by more than the step. The
  // silhouette's own pixels (whose neighbours are all as near or farther) stay.
  auto behind_edge = [&](int r, int c, std::size_t i) { return largest_step(r, c, i, distance) > max_edge_step; };
  std::vector<Vector3> out;
  if (step_behind) step_behind->clear();
  for (int r = 0; r < frame.height; r += stride) {
    for (int c = 0; c < frame.width; c += stride) {
      const std::size_t i = static_cast<std::size_t>(r * frame.width + c);
      if (!usable(i)) continue;
      if (edges && (!std::isfinite(frame.distance[i]) || behind_edge(r, c, i))) continue;
      out.emplace_back(frame.x[i], frame.y[i], frame.z[i]);
      if (step_behind) step_behind->push_back(largest_step(r, c, i, range));
    }
  }
  return out;
}

void ArmFitConfig::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("ArmFitConfig." + what); };
  if (!(huber_mm > 0)) fail("huber_mm must be > 0");
  if (gates_mm.empty()) fail("gates_mm needs at least one round");
  for (double g : gates_mm) {
    if (!(g > 0)) fail("gates_mm must be > 0");
  }
  if (!(reach > 0)) fail("reach must be > 0");
  if (!(table_margin_mm >= 0)) fail("table_margin_mm must be >= 0");
  if (!(disc_mask_mm >= 0)) fail("disc_mask_mm must be >= 0");
  if (!(coarse_gate_mm >= 0)) fail("coarse_gate_mm must be >= 0");
  if (!std::isfinite(table_below_base)) fail("table_below_base must be finite");
  if (max_points_per_pose < 1) fail("max_points_per_pose must be >= 1");
  if (coarse_yaw_steps < 0 || fine_yaw_steps < 0) fail("yaw steps must be >= 0");
  if (max_iterations < 1) fail("max_iterations must be >= 1");
  if (!(size_prior_mm >= 0)) fail("size_prior_mm must be >= 0");
  if (!(point_sigma_mm > 0)) fail("point_sigma_mm must be > 0");
  if (!(size_min_half_mm >= 0)) fail("size_min_half_mm must be >= 0");
  if (!(outline_px >= 0)) fail("outline_px must be >= 0");
  if (!(focal_px > 0)) fail("focal_px must be > 0");
  if (!(outline_step_mm > 0)) fail("outline_step_mm must be > 0");
  if (!(outline_behind_mm >= 0)) fail("outline_behind_mm must be >= 0");
  if (!(ray_step_mm >= 0)) fail("ray_step_mm must be >= 0");
  if (!(ray_behind_mm >= 0)) fail("ray_behind_mm must be >= 0");
  if (!(ray_footprint_px >= 0)) fail("ray_footprint_px must be >= 0");
  if (!(ray_weight > 0)) fail("ray_weight must be > 0");
  if (!(ray_front_mm >= 0)) fail("ray_front_mm must be >= 0");
}

bool SeesOutline(const arm::ArmShape& shape, const arm::ArmGeometry& geometry, const arm::JointAngles& q,
                 const RigidTransform& X_CB, const Vector3& p_C, double reach_px, double focal_px, double depth_step) {
  return NearOutline(shape, arm::LinkPoses(geometry, q.base, q.shoulder, q.elbow, q.wrist), X_CB.inverse(), p_C,
                     reach_px, focal_px, depth_step);
}

double ShapeDistance(const arm::ArmShape& shape, const arm::ArmGeometry& geometry, const arm::JointAngles& q,
                     const Vector3& p_B, int* nearest) {
  return NearestPart(shape, arm::LinkPoses(geometry, q.base, q.shoulder, q.elbow, q.wrist), p_B, nearest);
}

ArmFitResult FitArm(const std::vector<PoseCloud>& poses, const arm::ArmModel& nominal, const arm::ArmShape& shape,
                    const RigidTransform& X_CB_prior, const ArmFitConfig& config) {
  config.Validate();
  if (poses.empty()) throw std::invalid_argument("FitArm: no poses");
  if (shape.parts.empty()) throw std::invalid_argument("FitArm: the shape has no parts");
  ArmFitResult result;
  std::vector<int> all(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) all[i] = static_cast<int>(i);

  // Coarse search over the prior's turn about z_B, on at most ten poses and a thinned cloud.
  RigidTransform X_start = X_CB_prior;
  if (config.coarse_yaw_steps > 0) {
    std::vector<int> some;
    const std::size_t step = std::max<std::size_t>(1, poses.size() / 10);
    for (std::size_t i = 0; i < poses.size(); i += step) some.push_back(static_cast<int>(i));
    const double gate = common::MmToM(config.coarse_gate_mm > 0 ? config.coarse_gate_mm : config.gates_mm.front());
    auto score = [&](double yaw) {
      const RigidTransform X = common::MakeTransform(
          X_CB_prior.linear() * Eigen::AngleAxisd(yaw, Vector3::UnitZ()).toRotationMatrix(), X_CB_prior.translation());
      double cost = 0;
      Select(poses, some, nominal, shape, X, config, gate, 3, std::numeric_limits<int>::max(), &cost);
      return cost;
    };
    const double coarse = 2 * common::kPi / config.coarse_yaw_steps;
    double best_yaw = 0, best = score(0);
    for (int k = 1; k < config.coarse_yaw_steps; ++k) {
      const double s = score(k * coarse);
      if (s < best) best = s, best_yaw = k * coarse;
    }
    const double centre = best_yaw;
    for (int k = -config.fine_yaw_steps; k <= config.fine_yaw_steps; ++k) {
      if (k == 0) continue;
      const double yaw = centre + k * coarse / 4;
      const double s = score(yaw);
      if (s < best) best = s, best_yaw = yaw;
    }
    best_yaw = std::remainder(best_yaw, 2 * common::kPi);
    result.start_yaw_deg = common::RadToDeg(best_yaw);
    X_start = common::MakeTransform(
        X_CB_prior.linear() * Eigen::AngleAxisd(best_yaw, Vector3::UnitZ()).toRotationMatrix(), X_CB_prior.translation());
  }

  const Matrix3 R0 = X_start.linear();
  Parameters p;
  for (int i = 0; i < 3; ++i) p.t[i] = X_start.translation()[i];
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    p.servo[j][0] = nominal.servos[j].gain_deg_per_us;
    p.servo[j][1] = nominal.servos[j].offset_deg;
  }
  p.half_change.assign(shape.parts.size(), {0, 0, 0});
  const bool fit_sizes = config.size_prior_mm > 0;

  std::vector<Match> matches;
  ceres::Solver::Summary summary;
  for (std::size_t round = 0; round < config.gates_mm.size(); ++round) {
    const double gate_mm = config.gates_mm[round];
    const arm::ArmModel a = CurrentArm(p, nominal);
    const arm::ArmShape round_shape = CurrentShape(p, shape);
    matches = Select(poses, all, a, round_shape, CurrentX_CB(p, R0), config, common::MmToM(gate_mm), 1,
                     config.max_points_per_pose, nullptr, round > 0, true);
    if (matches.size() < 20) {
      result.message = "too few points near the arm's model (" + std::to_string(matches.size()) + ") at the " +
                       std::to_string(gate_mm) + " mm gate";
      result.converged = false;
      result.X_CB = CurrentX_CB(p, R0);
      result.arm = a;
      result.shape = round_shape;
      return result;
    }
    ceres::Problem problem;
    std::vector<bool> part_used(shape.parts.size(), false);
    for (const Match& m : matches) {
      const PoseCloud& pc = poses[static_cast<std::size_t>(m.pose)];
      const std::size_t part = static_cast<std::size_t>(m.part);
      const Vector3& p_C = pc.p_C[static_cast<std::size_t>(m.point)];
      ceres::CostFunction* cost = nullptr;
      if (m.ray) {
        cost = new ceres::AutoDiffCostFunction<RayResidual, 1, 3, 3, 2, 2, 2, 2, 3>(
            new RayResidual(p_C, pc.pulses, shape.parts[part], R0, nominal.geometry,
                            common::MmToM(std::max(gate_mm, config.ray_front_mm)), common::MmToM(gate_mm),
                            config.ray_footprint_px / config.focal_px, config.ray_weight));
      } else {
        cost = new ceres::AutoDiffCostFunction<PointResidual, 1, 3, 3, 2, 2, 2, 2, 3>(
            new PointResidual(p_C, pc.pulses, shape.parts[part], R0, nominal.geometry));
      }
      problem.AddResidualBlock(cost, new ceres::HuberLoss(config.huber_mm), p.omega, p.t, p.servo[0], p.servo[1],
                               p.servo[2], p.servo[3], p.half_change[part].data());
      part_used[part] = true;
    }
    // Sizes: free under their prior, or held.
    for (std::size_t s = 0; s < shape.parts.size(); ++s) {
      if (!part_used[s]) continue;
      if (!fit_sizes || shape.parts[s].half.minCoeff() < common::MmToM(config.size_min_half_mm)) {
        problem.SetParameterBlockConstant(p.half_change[s].data());
        continue;
      }
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SizePrior, 3, 3>(
                                   new SizePrior(config.point_sigma_mm / common::MmToM(config.size_prior_mm))),
                               nullptr, p.half_change[s].data());
    }
    // Gauge: the base offset stays at its nominal value.
    problem.SetManifold(p.servo[0], new ceres::SubsetManifold(2, {1}));
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = config.max_iterations;
    options.num_threads = 1;
    ceres::Solve(options, &problem, &summary);
    result.iterations += static_cast<int>(summary.iterations.size()) - 1;
    ++result.rounds;

    if (round + 1 == config.gates_mm.size() && config.compute_covariance &&
        summary.termination_type == ceres::CONVERGENCE) {
      ceres::Covariance::Options cov_options;
      cov_options.algorithm_type = ceres::DENSE_SVD;
      cov_options.null_space_rank = -1;
      ceres::Covariance covariance(cov_options);
      std::vector<std::pair<const double*, const double*>> blocks = {{p.omega, p.omega}, {p.t, p.t}};
      for (int j = 0; j < arm::kKinematicJointCount; ++j) blocks.push_back({p.servo[j], p.servo[j]});
      if (covariance.Compute(blocks, &problem)) {
        const int dof = std::max(1, static_cast<int>(matches.size()) - 13);
        const double s2 = 2.0 * summary.final_cost / dof;
        double c3[9], c2[4];
        covariance.GetCovarianceBlock(p.omega, p.omega, c3);
        for (int i = 0; i < 3; ++i) result.rotation_sigma_deg[i] = common::RadToDeg(std::sqrt(std::max(0.0, c3[4 * i] * s2)));
        covariance.GetCovarianceBlock(p.t, p.t, c3);
        for (int i = 0; i < 3; ++i) result.translation_sigma_mm[i] = 1e3 * std::sqrt(std::max(0.0, c3[4 * i] * s2));
        for (int j = 0; j < arm::kKinematicJointCount; ++j) {
          covariance.GetCovarianceBlock(p.servo[j], p.servo[j], c2);
          result.gain_sigma_deg_per_us[static_cast<std::size_t>(j)] = std::sqrt(std::max(0.0, c2[0] * s2));
          result.offset_sigma_deg[static_cast<std::size_t>(j)] = j == 0 ? 0.0 : std::sqrt(std::max(0.0, c2[3] * s2));
        }
        result.covariance_ok = true;
      }
    }
  }
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.message = summary.message;
  result.X_CB = CurrentX_CB(p, R0);
  result.arm = CurrentArm(p, nominal);
  result.shape = CurrentShape(p, shape);
  // The last round's points under the final estimate.
  result.points_used = static_cast<int>(matches.size());
  result.ray_points = static_cast<int>(std::count_if(matches.begin(), matches.end(), [](const Match& m) { return m.ray; }));
  result.residual_rms_mm = 1e3 * MatchesRms(poses, matches, result.arm, result.shape, result.X_CB);
  return result;
}

CloudResidual EvaluateFit(const std::vector<PoseCloud>& poses, const arm::ArmModel& arm, const arm::ArmShape& shape,
                          const RigidTransform& X_CB, const ArmFitConfig& config, double gate_mm) {
  std::vector<int> all(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) all[i] = static_cast<int>(i);
  const std::vector<Match> matches =
      Select(poses, all, arm, shape, X_CB, config, common::MmToM(gate_mm), 1, std::numeric_limits<int>::max(), nullptr);
  CloudResidual out;
  if (matches.empty()) return out;
  out.points = static_cast<int>(matches.size());
  out.rms_mm = 1e3 * MatchesRms(poses, matches, arm, shape, X_CB);
  return out;
}

}  // namespace tofarm::markerless
