#pragma once
/// The markerless calibration's estimator (issue #20, the paper's future work: "identify the
/// arm based on geometric features"): from the point clouds of the procedure's poses and the
/// pulse widths commanded at each, estimate X_CB and every positioning servo's gain and offset
/// by fitting the arm's solid shape (arm::ArmShape, posed by forward kinematics through the
/// servo maps) to all clouds at once: a robust (Huber) point-to-surface fit in Ceres.
///
/// Which points are the arm's: a cloud holds the table, the wall and the arm. A point is
/// used when it lies within `reach` of B's origin (a range gate about the base by the current
/// X_CB), above the table plane (z_B above −table_below_base + table_margin) and within the
/// round's gate of the posed model's surface. The gates shrink round by round (the model's
/// nearest part is chosen again for every point each round, an ICP-style alternation).
///
/// Start: a rough X_CB prior from the user (where the camera looks at the base from, within
/// a few centimetres and degrees) and the nominal servo maps; the prior's turn about B's z
/// axis is not trusted: a coarse search over that yaw (full circle, then finer about the best)
/// picks the start. Gauge: turning B about its z axis and changing the base servo's offset
/// look the same, so the base offset is held at its nominal value (as calib::Refinement does).
///
/// Lengths are metres, angles radians, unless a name carries a unit.

#include <array>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/arm_shape.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"
#include "tofarm/tof/frame.h"

namespace tofarm::markerless {

/// One pose of the procedure: the pulse widths sent (µs, indexed by arm::Joint) and the
/// cloud of the frame captured there (C, m).
struct PoseCloud {
  arm::PulseWidths pulses{};
  std::vector<common::Vector3> p_C;
  /// Empty, or one a point: how much farther the point's pixel lies than its nearest valid
  /// 4-neighbour on the image (range, m; 0 when no neighbour is nearer). CloudFromFrame fills
  /// it; ArmFitConfig::ray_step_mm reads it (the farther pixel beside a range step is the one
  /// a silhouette mixes with what lies behind).
  std::vector<double> step_behind;
};

/// The valid pixels' (x, y, z) of a frame (C, m), every `stride`-th pixel along rows and
/// columns; a pixel flagged saturated is left out even when valid (an average's pixel that
/// saturated in some of its frames: beside a retro-reflective disc on the arm). With `max_edge_step` > 0 (m), a pixel is left out when one of its four valid
/// neighbours is nearer than it by more than that (radial distance): at a silhouette a pixel
/// sees both the arm and what lies behind it, and the AMCW phase of the mix puts its point
/// between the two (a flying pixel), behind the arm's edge pixels, which stay. Throws std::invalid_argument when
/// stride < 1, max_edge_step < 0 or the frame has no xyz images. `step_behind` (when given)
/// gets one value a kept point: PoseCloud::step_behind's (by the points' ranges |p_C|).
std::vector<common::Vector3> CloudFromFrame(const tof::Frame& frame, int stride = 1, double max_edge_step = 0,
                                            std::vector<double>* step_behind = nullptr);

struct ArmFitConfig {
  /// Huber scale of the point-to-surface residual, mm.
  double huber_mm = 2.0;
  /// The gate of each round, mm: a point farther from the posed model is not used.
  std::vector<double> gates_mm = {40, 20, 10, 6, 6};
  /// The coarse yaw search's cost truncates each point's distance here, mm (0: at the first
  /// round's gate). 80 (was the first gate, 40): on an arm with discs at 1.3 m the 40 mm search
  /// started the fit in a wrong minimum (22 mm TCP RMS, accepted), 80 mm at 3.5 mm; elsewhere
  /// within 0.05 mm or better (bench/markerless_study, docs/calibration.md).
  double coarse_gate_mm = 80;
  /// Range gate about B's origin: points farther are not the arm's, m.
  double reach = 0.50;
  /// Points less than this above the table plane are the table's, mm.
  double table_margin_mm = 8.0;
  /// Height of B above the table (the nominal arm's workspace.table_below_base when it has one).
  double table_below_base = 0.070;
  /// At most this many points of a pose enter a round (evenly spread over the gated points).
  int max_points_per_pose = 400;
  /// Coarse yaw search: steps over the full circle, then `fine_yaw_steps` on each side of the
  /// best at a quarter of the coarse step. 0: trust the prior's yaw.
  int coarse_yaw_steps = 36;
  int fine_yaw_steps = 4;
  /// Fit the parts of the base and the turret (links kBase, kTurret: the housing, the turret
  /// plate, the shoulder servo) too. Off by default: seen alike in every pose, an error of
  /// their model pulls X_CB (bench/markerless_study measured 3.67 mm TCP RMS with the base
  /// parts in, 2.9 without them, 2.76 without the turret's too); they still gate points, so a
  /// housing point never matches a moving part.
  bool fit_base_parts = false;
  /// The fitted parts' sizes: each half extent (a cylinder's radius and half length) is
  /// estimated too, with a zero-mean prior of this 1σ, mm (the model's dimensions are known
  /// to a few mm). 0 (default): the sizes are held. bench/markerless_study measured it worse
  /// (default scene, ideal servos: TCP 3.48 mm RMS at 2 mm, 2.76 held; docs/calibration.md).
  double size_prior_mm = 0;
  /// Only parts whose half extents are all at least this are sized, mm (a thin plate's or a
  /// finger's thickness is seen at its edges only, in the silhouette's mixed pixels).
  double size_min_half_mm = 5.0;
  /// The points' scatter about the surface, mm: it weighs the size prior against the points.
  double point_sigma_mm = 1.5;
  /// The model-predicted silhouette (a mixed-pixel test by the model, not the data): from the
  /// second round on, a point is left out when its pixel sees the outline of the model posed
  /// by the current estimate: of the rays this many pixels to either side of its own (along
  /// the image's u and v) and its own, one misses the model, or their hits' ranges jump (a
  /// second difference over `outline_step_mm`: one part in front of another). Such a pixel
  /// mixes the arm with what lies behind it. 0 (default): no test. bench/markerless_study
  /// measured no setting that is better on all six of its runs (docs/calibration.md).
  double outline_px = 0;
  /// The camera's focal length, px (for outline_px: the SR4000's fx, 88 / tan 21.8°;
  /// markerless::CalibrateMarkerless sets the camera's own).
  double focal_px = 220.0;
  double outline_step_mm = 10.0;
  /// The hand's points are tested too (false: they are kept whatever their pixel sees; the
  /// thin hand is mostly silhouette).
  bool outline_hand = true;
  /// > 0, mm: such a point is left out only when it lies this far behind the model's hit along
  /// its own pixel's ray (a mix with a farther background pushes a point back, never forward);
  /// 0: every such point is left out.
  double outline_behind_mm = 0;
  /// > 0, mm: the arm carries the target discs (retro-reflective: their pixels saturate, and
  /// farther away the pixels at their rims mix the disc's light with the arm's and move towards
  /// the disc), which the shape has not: a point within this distance of a disc's centre
  /// (where the current estimate puts it: target_offset from its joint, the tool target along
  /// the gripper; arm::ForwardKinematics) is left out. 0 (default): no disc on the arm.
  double disc_mask_mm = 0;
  /// The mixed pixels' ray residual (issue #20; off by default). A pixel on the arm's
  /// silhouette mixes the arm with what lies behind it: its range is pulled back, but its ray
  /// still passes within its footprint of the arm's edge. Such a point (chosen below) enters
  /// the fit by its ray instead of its position: the residual is the closest approach to its
  /// part (the fitted part nearest the ray) of the ray's segment from `ray_front_mm` (at least
  /// the round's gate) in front of the measured range to the gate behind it, less the pixel's
  /// half footprint (`ray_footprint_px` pixels at that range, focal_px), and 0 when the ray
  /// comes within that of the part (a one-sided, hinge residual).
  /// Which points: those whose pixel lies more than `ray_step_mm` behind a neighbour
  /// (PoseCloud::step_behind, from the data; 0: not this test), and, from the second round on,
  /// those lying more than `ray_behind_mm` beyond the posed model's first hit along their ray
  /// or whose ray misses the model (0: not this test). Off by default: bench/markerless_study
  /// measured it removing most of the mixed pixels' bias with the exact shape and no noise (wrist
  /// offset −0.735° → −0.198° at 10 mm) but no better on the six runs or the shape draws with
  /// the mismatched model and the noise (docs/calibration.md, "The mixed pixels' rays").
  double ray_step_mm = 0;
  double ray_behind_mm = 0;
  double ray_footprint_px = 0.5;
  /// The ray's segment reaches this far in front of the measured range (at least the gate),
  /// mm: a mix with a farther background puts the point behind the edge its ray grazes.
  double ray_front_mm = 30;
  /// The ray residual's weight against a point's (1: the same).
  double ray_weight = 1.0;
  int max_iterations = 30;  ///< Ceres iterations per round
  bool compute_covariance = true;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

struct ArmFitResult {
  bool converged = false;  ///< the last round converged
  std::string message;     ///< Ceres' last termination message
  common::RigidTransform X_CB = common::RigidTransform::Identity();
  arm::ArmModel arm;  ///< the nominal arm with the fitted maps of base gain, shoulder, elbow, wrist
  arm::ArmShape shape;  ///< the model's shape with the fitted sizes (the given one when they are held)
  double start_yaw_deg = 0;  ///< the coarse search's turn of the prior about z_B
  /// 1σ (Ceres' covariance scaled by the residuals' variance; the points' errors are taken as
  /// independent, which neighbouring pixels are not, so these are lower bounds).
  common::Vector3 rotation_sigma_deg = common::Vector3::Zero();
  common::Vector3 translation_sigma_mm = common::Vector3::Zero();
  std::array<double, arm::kKinematicJointCount> gain_sigma_deg_per_us{};
  std::array<double, arm::kKinematicJointCount> offset_sigma_deg{};  ///< base: 0 (the gauge)
  bool covariance_ok = false;
  double residual_rms_mm = 0;  ///< RMS point-to-surface distance of the last round's points
  int points_used = 0;         ///< points in the last round
  int ray_points = 0;          ///< of those, the ones fitted by their ray (ArmFitConfig::ray_step_mm)
  int rounds = 0;
  int iterations = 0;  ///< Ceres iterations, all rounds
};

/// Fits `shape` posed by `nominal`'s kinematics to `poses`. Throws std::invalid_argument when
/// `poses` is empty or the config is bad. An arm not found (no point near the model after the
/// search) is a result with converged = false and the reason in `message`.
ArmFitResult FitArm(const std::vector<PoseCloud>& poses, const arm::ArmModel& nominal,
                    const arm::ArmShape& shape, const common::RigidTransform& X_CB_prior,
                    const ArmFitConfig& config = {});

/// How well a fitted arm explains clouds it was not fitted to (held-out poses): the RMS
/// point-to-surface distance of the points within `gate_mm` of the model (gated as FitArm
/// does), and how many there were.
struct CloudResidual {
  double rms_mm = 0;
  int points = 0;
};
CloudResidual EvaluateFit(const std::vector<PoseCloud>& poses, const arm::ArmModel& arm,
                          const arm::ArmShape& shape, const common::RigidTransform& X_CB,
                          const ArmFitConfig& config, double gate_mm);

/// The union's signed distance from p_B to the shape posed at q (m), and which part is
/// nearest (index into shape.parts).
double ShapeDistance(const arm::ArmShape& shape, const arm::ArmGeometry& geometry,
                     const arm::JointAngles& q, const common::Vector3& p_B, int* nearest = nullptr);

/// Whether the pixel whose ray (from C's origin) passes through p_C sees the outline of the
/// shape posed at q with the arm's base at X_CB: of its own ray and the rays `reach_px` pixels
/// to either side along the image's u and v (focal length `focal_px`), one misses the shape,
/// or their hits' ranges are not in line (a second difference over `depth_step`, m: a face in
/// front of another). ArmFitConfig::outline_px's test.
bool SeesOutline(const arm::ArmShape& shape, const arm::ArmGeometry& geometry, const arm::JointAngles& q,
                 const common::RigidTransform& X_CB, const common::Vector3& p_C, double reach_px, double focal_px,
                 double depth_step);

}  // namespace tofarm::markerless
