#pragma once
/// The joint refinement: one Ceres problem over every observation (every captured target
/// position in C of every pose used for fitting) for X_CB, every servo's gain and offset
/// and, optionally, the link lengths and the target offsets, with a robust (Huber) loss.
///
/// Model of one observation (pose i, target k):
///   p_CT = Exp(ω) · R0 · FK_k(geometry, angles(pulses_i)) + t
/// where FK is the arm's one forward kinematics (arm::ForwardKinematicsT) on Ceres Jets.
/// with the rotation written as a small rotation ω about C's axes applied to the start
/// R0, so ω's covariance is directly the rotation's 1σ about C's axes. The base servo's
/// offset is held at its start value: rotating B about its z axis and shifting the base
/// offset by the same angle predict identical points (a gauge freedom), so the base
/// offset fixes where B's x axis points.
///
/// Optionally (RefinementConfig::range_model, issue #19) the camera's range-error model
/// (tof/range_correction.h: an offset and the cyclic sine/cosine pair at a known period) is
/// estimated in the same problem: each measured point is corrected along its ray,
///   p_CT' = p_CT · (r − e(r)) / r,  r = |p_CT|,
/// before it is compared with the prediction. The arm's rigid geometry is the reference: a
/// range error bends the measured arm (its targets at different ranges move by different
/// amounts along different rays), which no pose of a rigid arm explains. A range scale is
/// not estimated: it is a scale of the whole scene about C, which the link lengths and X_CB's
/// translation absorb exactly.

#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/calib/observations.h"
#include "tofarm/tof/range_correction.h"

namespace tofarm::calib {

struct RefinementConfig {
  bool refine_geometry = true;  ///< estimate shoulder_elbow, elbow_wrist, target offset, tool target
  double huber_delta_mm = 2.0;  ///< residuals above this (mm) count linearly
  int max_iterations = 100;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  bool compute_covariance = true;
  /// The range-error terms estimated with the rest (kNone: the measured points as they are).
  /// Off by default: see docs/calibration.md "Range-error model" for the figures with and
  /// without it.
  tof::RangeModel range_model = tof::RangeModel::kNone;
  /// The cyclic term's period, m: a quarter of the unambiguous range (tof::CyclicPeriod of
  /// the camera's modulation frequency; 1.2491 m at the SR4000's 30 MHz).
  double cyclic_period = tof::CyclicPeriod(30e6);
  /// A prior on the estimated lengths (shoulder_elbow, elbow_wrist, target_offset and
  /// tool_target): each is pulled towards `geometry_prior`'s value with a 1σ of
  /// `geometry_prior_sigma` (m), weighted against target residuals of
  /// `prior_measurement_sigma` (m, the target positions' 1σ). nullopt: no prior (the lengths
  /// are free). A range offset is close to a scale of the scene about C, which free lengths
  /// absorb; the arm's known lengths are what fixes that scale (docs/calibration.md).
  std::optional<arm::ArmGeometry> geometry_prior;
  double geometry_prior_sigma = 0.5e-3;
  double prior_measurement_sigma = 0.25e-3;
  /// How each target's residual is weighted (issue #16).
  ///  - kIsotropic: every target alike, its distance measured–predicted in mm.
  ///  - kCovariance: generalised least squares on the targets' own covariances with a
  ///    systematic floor: the residual r (mm) is whitened by its covariance_CT plus an
  ///    isotropic `bias_floor_mm`² (the centroid bias that the sensor noise does not hold) and
  ///    scaled back by the floor, r' = σ_b (Σ + σ_b² I)^{-½} r, so that a direction whose noise
  ///    is well below the floor weighs as with kIsotropic (and the Huber threshold keeps its
  ///    meaning) while the noisy direction along the ray weighs less. A measurement without a
  ///    covariance is weighted isotropically.
  enum class Weighting { kIsotropic, kCovariance };
  /// kCovariance by default (issue #16, docs/calibration.md "Weighting by the targets' covariance").
  Weighting weighting = Weighting::kCovariance;
  double bias_floor_mm = 0.1;
  /// The correlation ρ ∈ [0, 1] of the tool and wrist discs' systematic errors within one
  /// capture (issue #16: the two neighbouring discs' centroids are biased alike as the gripper
  /// turns between them). ρ > 0 measures the tool target partly from the wrist target of its
  /// capture (TargetMeasurement::capture): its residual is e_tool − B e_wrist (e = predicted −
  /// measured), B = ρ I with kIsotropic (ρ = 1: the difference of the two, as the paper's
  /// step-by-step wrist angle) and with kCovariance the tool conditioned on the wrist under a
  /// systematic part bias_floor_mm² I on each, correlated by ρ. 0: every target on its own.
  double tool_wrist_correlation = 0.5;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// "isotropic", "covariance" (the calibration file's and the CLI's names).
std::string WeightingName(RefinementConfig::Weighting weighting);
/// nullopt for any other name.
std::optional<RefinementConfig::Weighting> WeightingFromName(const std::string& name);

/// One measurement of the refinement: a target's measured position for known pulse widths
/// (targets::TargetObservation is what the centroid estimator makes of a frame).
struct TargetMeasurement {
  arm::PulseWidths pulses{};
  arm::Target target = arm::Target::kShoulder;
  common::Vector3 p_CT = common::Vector3::Zero();  ///< measured, C, metres
  /// Its covariance in C, m² (the centroid's propagated sensor noise); zero: not known.
  common::Matrix3 covariance_CT = common::Matrix3::Zero();
  /// Measurements of the same capture (≥ 0; −1: none shared) share a range offset of variance
  /// `common_mode_range_variance` (m²) along their rays (PoseObservation's), which correlates
  /// them; each covariance_CT holds its own share.
  int capture = -1;
  double common_mode_range_variance = 0;
};

/// 1σ of each estimated quantity (0 when held fixed or not computed). What they are made of
/// is RefinementResult::sigma_source.
struct RefinementSigmas {
  common::Vector3 rotation_deg = common::Vector3::Zero();  ///< about C's x, y, z
  common::Vector3 translation_mm = common::Vector3::Zero();
  std::array<double, arm::kKinematicJointCount> gain_deg_per_us{};
  std::array<double, arm::kKinematicJointCount> offset_deg{};
  double shoulder_elbow_mm = 0, elbow_wrist_mm = 0, target_offset_mm = 0, tool_target_mm = 0;
};

struct RefinementResult {
  bool converged = false;
  double initial_cost = 0;
  double final_cost = 0;
  int iterations = 0;
  std::string message;
  int observations = 0;
  double residual_rms_mm = 0;  ///< over every observation, distance measured–predicted
  double residual_max_mm = 0;
  common::RigidTransform X_CB = common::RigidTransform::Identity();
  arm::ArmModel arm;  ///< refined maps and geometry
  bool covariance_ok = false;
  /// How `sigmas` were formed.
  ///  - kMeasurementNoise (every measurement has a positive definite covariance_CT): the
  ///    measurements' own covariances propagated through the estimator as it is (the
  ///    Huber-weighted, RefinementConfig::weighting-weighted least squares, linearised at the
  ///    solution): C = A⁻¹ (Σ w² Jᵢᵀ Σᵢ Jᵢ) A⁻¹, A = Σ w Jᵢᵀ Jᵢ (+ the geometry prior),
  ///    Σᵢ = covariance_CT, and between two measurements i, k of one capture v·r̂ᵢ r̂ₖᵀ (v its
  ///    common-mode range variance, r̂ the unit rays); a tool residual conditioned on the wrist
  ///    (tool_wrist_correlation) carries the wrist measurement's error too.
  ///    The precision: what varies with the sensor's
  ///    noise from one calibration to the next. Systematic errors (a centroid's bias on an
  ///    oblique disc, a range error, servo play) are not in them: variance_factor shows how
  ///    far the residuals exceed the noise.
  ///  - kResidualScatter (some measurement without a covariance): A⁻¹ scaled by the residuals' own
  ///    variance Σ r² / (3·m − parameters), which counts any systematic part of the residuals
  ///    as noise as well.
  enum class SigmaSource { kMeasurementNoise, kResidualScatter };
  SigmaSource sigma_source = SigmaSource::kResidualScatter;
  RefinementSigmas sigmas;
  /// Σ rᵢᵀ Σᵢ⁻¹ rᵢ / (3·m − parameters) over the target residuals with their covariances
  /// (kMeasurementNoise only; 0 otherwise): about 1 when the residuals are the sensor's
  /// noise, larger by the systematic errors' share. √variance_factor · sigmas is the 1σ the
  /// residuals' scatter alone would give.
  double variance_factor = 0;
  /// The estimated range-error model with its 1σ (model kNone when not estimated).
  tof::RangeCorrection range_correction;
};

/// Refines `X_CB_start` and `arm_start` against `observations`. `calibrate_joint[j]`
/// false keeps joint j's map fixed (the wrist without a tool target). The 1σ: see
/// RefinementResult::sigma_source.
/// Throws std::invalid_argument when there are no observations.
RefinementResult RefineCalibration(const std::vector<TargetMeasurement>& observations,
                                   const common::RigidTransform& X_CB_start,
                                   const arm::ArmModel& arm_start,
                                   const std::array<bool, arm::kKinematicJointCount>& calibrate_joint,
                                   const RefinementConfig& config = {});

}  // namespace tofarm::calib

namespace tofarm::calib {

/// What the refinement would learn from measurements at given poses: its Gauss–Newton
/// information JᵀJ about the parameters RefineCalibration estimates (the same residuals, in
/// mm with unit variance, without the robust loss), at the model (`X_CB`, `arm`). The
/// parameters, in order: the rotation about C's x, y, z (rad), the translation (m), the base
/// gain, then gain and offset of every other calibrated joint (deg/µs, deg; the wrist's only
/// when a measurement of the tool target is given), then shoulder_elbow, elbow_wrist,
/// target_offset and, with the tool target, tool_target (m) when config.refine_geometry.
/// The measured positions in `at` are not used (only its pulses and targets). For experiment
/// design (pose_design.h): the inverse is the parameters' covariance for unit noise.
struct RefinementInformation {
  Eigen::MatrixXd information;
  std::vector<std::string> parameters;  ///< a name per row/column
};
/// Throws std::invalid_argument when `at` is empty.
RefinementInformation InformationOf(const std::vector<TargetMeasurement>& at,
                                    const common::RigidTransform& X_CB, const arm::ArmModel& arm,
                                    const std::array<bool, arm::kKinematicJointCount>& calibrate_joint,
                                    const RefinementConfig& config = {});

}  // namespace tofarm::calib
