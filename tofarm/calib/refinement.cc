#include "tofarm/calib/refinement.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "tofarm/common/units.h"

namespace tofarm::calib {
namespace {

using common::Vector3;

// Parameter blocks: servo block j = {gain_deg_per_us, offset_deg}; geometry block =
// {shoulder_elbow, elbow_wrist, target_offset, tool_target} in metres.
constexpr int kGeometrySize = 4;
// The names of the geometry block's and the range-error block's scalars, in block order (as
// RefinementInformation::parameters names them).
constexpr const char* kGeometryNames[kGeometrySize] = {"shoulder_elbow", "elbow_wrist", "target_offset",
                                                       "tool_target"};
constexpr const char* kRangeNames[tof::kRangeErrorParameters] = {"range_offset", "range_sin", "range_cos"};

// The target's position in B by the arm's one forward kinematics (arm::ForwardKinematicsT),
// with the servo maps and the estimated lengths as parameters; wrist_tool is not estimated
// (no target sits at the tool centre point), so it enters as its fixed value.
template <typename T>
void TargetInB(const T* base, const T* shoulder, const T* elbow, const T* wrist,
               const T* geometry, double wrist_tool, const arm::PulseWidths& pulses,
               arm::Target target, T* p_B) {
  auto angle = [&](const T* servo, arm::Joint j) {
    return arm::JointAngleFromPulse(servo[0], servo[1], pulses[static_cast<int>(j)]);
  };
  arm::GeometryT<T> g{geometry[0], geometry[1], T(wrist_tool), geometry[2], {}};
  if (target == arm::Target::kTool) g.tool_target = geometry[3];
  const arm::ArmPointsT<T> points =
      arm::ForwardKinematicsT(g, angle(base, arm::Joint::kBase), angle(shoulder, arm::Joint::kShoulder),
                              angle(elbow, arm::Joint::kElbow), angle(wrist, arm::Joint::kWrist));
  const auto* p = points.target(target);
  for (int i = 0; i < 3; ++i) p_B[i] = (*p)[i];
}

// σ_b (C)^{-½} for a covariance C in mm² (the identity scaled when C is not positive definite).
common::Matrix3 WhitenScaled(const common::Matrix3& cov_mm2, double floor_mm) {
  const Eigen::SelfAdjointEigenSolver<common::Matrix3> eigen(0.5 * (cov_mm2 + cov_mm2.transpose()));
  if (!cov_mm2.allFinite() || eigen.info() != Eigen::Success || !(eigen.eigenvalues().minCoeff() > 0)) {
    return common::Matrix3::Identity();
  }
  const Vector3 scale = (floor_mm * floor_mm * eigen.eigenvalues().cwiseInverse()).cwiseSqrt();
  return eigen.eigenvectors() * scale.asDiagonal() * eigen.eigenvectors().transpose();
}

bool HasCovariance(const TargetMeasurement& m) {
  return m.covariance_CT.allFinite() && m.covariance_CT.trace() > 0;
}

// One measurement's residual r = W (e − B e_ref): e = predicted − measured (mm) and, with a
// `reference` measurement (the wrist target of the same capture, ResidualModelsOf), less its
// own e_ref times B.
struct TargetResidual {
  TargetResidual(const TargetMeasurement& o, const std::optional<TargetMeasurement>& reference,
                 const common::Matrix3& R0, double wrist_tool, double cyclic_period, const common::Matrix3& W,
                 const common::Matrix3& B)
      : obs(o), reference(reference), R0(R0), wrist_tool(wrist_tool), cyclic_period(cyclic_period), W(W), B(B) {}

  // predicted − measured for `m`, m.
  template <typename T>
  void Error(const TargetMeasurement& m, const T* omega, const T* t, const T* base, const T* shoulder,
             const T* elbow, const T* wrist, const T* geometry, const T* range, T* e) const {
    T p_B[3];
    TargetInB(base, shoulder, elbow, wrist, geometry, wrist_tool, m.pulses, m.target, p_B);
    T q[3];
    for (int i = 0; i < 3; ++i) {
      q[i] = T(R0(i, 0)) * p_B[0] + T(R0(i, 1)) * p_B[1] + T(R0(i, 2)) * p_B[2];
    }
    T p_C[3];
    ceres::AngleAxisRotatePoint(omega, q, p_C);
    // The measured point corrected along its ray by the range-error model (a point at C
    // itself, as InformationOf's design measurements hold, has no ray: left as it is).
    const double r = m.p_CT.norm();
    const T scale = r > 0 ? (T(r) - tof::RangeErrorT(range, cyclic_period, T(r))) / T(r) : T(1.0);
    for (int i = 0; i < 3; ++i) e[i] = p_C[i] + t[i] - T(m.p_CT[i]) * scale;
  }

  template <typename T>
  bool operator()(const T* omega, const T* t, const T* base, const T* shoulder, const T* elbow,
                  const T* wrist, const T* geometry, const T* range, T* residual) const {
    T e[3];
    Error(obs, omega, t, base, shoulder, elbow, wrist, geometry, range, e);
    if (reference) {
      T e_ref[3];
      Error(*reference, omega, t, base, shoulder, elbow, wrist, geometry, range, e_ref);
      for (int i = 0; i < 3; ++i) e[i] -= T(B(i, 0)) * e_ref[0] + T(B(i, 1)) * e_ref[1] + T(B(i, 2)) * e_ref[2];
    }
    for (int i = 0; i < 3; ++i) e[i] *= T(1e3);
    for (int i = 0; i < 3; ++i) residual[i] = T(W(i, 0)) * e[0] + T(W(i, 1)) * e[1] + T(W(i, 2)) * e[2];
    return true;
  }

  TargetMeasurement obs;
  std::optional<TargetMeasurement> reference;
  common::Matrix3 R0;
  double wrist_tool;
  double cyclic_period;
  common::Matrix3 W;  ///< the residual's weight
  common::Matrix3 B;  ///< the reference's coefficient
};

// How each measurement's residual is formed (TargetResidual): its reference (the index of
// the wrist measurement of its capture for a tool measurement when
// config.tool_wrist_correlation > 0, −1: none), the reference's coefficient B, the weight W, and
// the covariance of e − B e_ref from the measurements' noise alone (m², for χ²).
//  - kIsotropic: W = I, B = ρ I.
//  - kCovariance: each target's error is its noise Σ plus a systematic part of σ_b² I, the tool's
//    and the wrist's of one capture correlated by ρ. Conditioning the tool on the wrist (the
//    whitening of the pair by blocks): B = ρ σ_b² C_w⁻¹ with C_w = Σ_w + σ_b² I, and
//    W = σ_b (C_t − ρ² σ_b⁴ C_w⁻¹)^{-½} with C_t = Σ_t + σ_b² I; W = σ_b C^{-½} without a reference.
// A measurement without a covariance is weighted by the identity (and B = ρ I).
struct ResidualModel {
  int reference = -1;
  common::Matrix3 B = common::Matrix3::Zero();
  common::Matrix3 W = common::Matrix3::Identity();
  common::Matrix3 noise_covariance = common::Matrix3::Zero();
};

std::vector<ResidualModel> ResidualModelsOf(const std::vector<TargetMeasurement>& measurements,
                                            const RefinementConfig& config) {
  std::vector<ResidualModel> models(measurements.size());
  const double rho = config.tool_wrist_correlation;
  const double floor2 = config.bias_floor_mm * config.bias_floor_mm;
  const bool weighted = config.weighting == RefinementConfig::Weighting::kCovariance;
  for (std::size_t i = 0; i < measurements.size(); ++i) {
    const TargetMeasurement& mi = measurements[i];
    ResidualModel& model = models[i];
    if (rho > 0 && mi.target == arm::Target::kTool && mi.capture >= 0) {
      for (std::size_t k = 0; k < measurements.size(); ++k) {
        if (measurements[k].target == arm::Target::kWrist && measurements[k].capture == mi.capture) {
          model.reference = static_cast<int>(k);
          break;
        }
      }
    }
    const TargetMeasurement* ref =
        model.reference >= 0 ? &measurements[static_cast<std::size_t>(model.reference)] : nullptr;
    const common::Matrix3 I = common::Matrix3::Identity();
    const common::Matrix3 sigma_t = mi.covariance_CT * 1e6;
    if (ref) model.B = rho * I;
    if (weighted && HasCovariance(mi) && (!ref || HasCovariance(*ref))) {
      const common::Matrix3 C_t = sigma_t + floor2 * I;
      if (ref) {
        const common::Matrix3 C_w_inv = (ref->covariance_CT * 1e6 + floor2 * I).inverse();
        model.B = rho * floor2 * C_w_inv;
        model.W = WhitenScaled(C_t - rho * rho * floor2 * floor2 * C_w_inv, config.bias_floor_mm);
      } else {
        model.W = WhitenScaled(C_t, config.bias_floor_mm);
      }
    }
    model.noise_covariance = mi.covariance_CT;
    if (ref) model.noise_covariance += model.B * ref->covariance_CT * model.B.transpose();
  }
  return models;
}

// The prior on the estimated lengths: (g − g0) / σ_g · σ_m, in mm like the target residuals.
struct GeometryPrior {
  std::array<double, kGeometrySize> g0{};
  std::array<double, kGeometrySize> weight{};  // σ_m / σ_g · 1e3 (0: no prior on that length)

  template <typename T>
  bool operator()(const T* geometry, T* residual) const {
    for (int i = 0; i < kGeometrySize; ++i) residual[i] = (geometry[i] - T(g0[i])) * T(weight[i]);
    return true;
  }
};

struct Parameters {
  double omega[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};
  double servo[arm::kKinematicJointCount][2] = {};
  double geometry[kGeometrySize] = {};
  double range[tof::kRangeErrorParameters] = {0, 0, 0};  ///< offset, a_s, a_c (m)
};

void Load(const arm::ArmModel& arm, Parameters& p) {
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    p.servo[j][0] = arm.servos[j].gain_deg_per_us;
    p.servo[j][1] = arm.servos[j].offset_deg;
  }
  p.geometry[0] = arm.geometry.shoulder_elbow;
  p.geometry[1] = arm.geometry.elbow_wrist;
  p.geometry[2] = arm.geometry.target_offset;
  p.geometry[3] = arm.geometry.tool_target.value_or(0.0);
}

}  // namespace

void RefinementConfig::Validate() const {
  if (!(huber_delta_mm > 0)) throw std::invalid_argument("RefinementConfig.huber_delta_mm must be > 0");
  if (max_iterations < 1) throw std::invalid_argument("RefinementConfig.max_iterations must be >= 1");
  if (!(function_tolerance > 0) || !(parameter_tolerance > 0)) {
    throw std::invalid_argument("RefinementConfig tolerances must be > 0");
  }
  if (!(cyclic_period > 0)) throw std::invalid_argument("RefinementConfig.cyclic_period must be > 0");
  if (!(geometry_prior_sigma > 0) || !(prior_measurement_sigma > 0)) {
    throw std::invalid_argument("RefinementConfig.geometry_prior_sigma and prior_measurement_sigma must be > 0");
  }
  if (!(bias_floor_mm > 0) || !std::isfinite(bias_floor_mm)) {
    throw std::invalid_argument("RefinementConfig.bias_floor_mm must be > 0 and finite");
  }
  if (!(tool_wrist_correlation >= 0 && tool_wrist_correlation <= 1)) {
    throw std::invalid_argument("RefinementConfig.tool_wrist_correlation must be in [0, 1]");
  }
}

std::string WeightingName(RefinementConfig::Weighting weighting) {
  return weighting == RefinementConfig::Weighting::kCovariance ? "covariance" : "isotropic";
}

std::optional<RefinementConfig::Weighting> WeightingFromName(const std::string& name) {
  if (name == "isotropic") return RefinementConfig::Weighting::kIsotropic;
  if (name == "covariance") return RefinementConfig::Weighting::kCovariance;
  return std::nullopt;
}

namespace {

// `p` loaded from `arm` and X_CB's translation, and one TargetResidual a measurement added to
// `problem` (robust with the Huber loss when `robust`); a tool measurement is skipped when the
// arm has no tool target. Returns whether any tool measurement was added.
bool AddTargetResiduals(const std::vector<TargetMeasurement>& measurements, const common::RigidTransform& X_CB,
                        const arm::ArmModel& arm, const RefinementConfig& config, bool robust, Parameters& p,
                        ceres::Problem& problem) {
  const bool has_tool = arm.geometry.tool_target.has_value();
  Load(arm, p);
  for (int i = 0; i < 3; ++i) p.t[i] = X_CB.translation()[i];
  const common::Matrix3 R0 = X_CB.linear();
  bool uses_tool = false;
  const std::vector<ResidualModel> models = ResidualModelsOf(measurements, config);
  for (std::size_t i = 0; i < measurements.size(); ++i) {
    const TargetMeasurement& o = measurements[i];
    if (o.target == arm::Target::kTool) {
      if (!has_tool) continue;
      uses_tool = true;
    }
    std::optional<TargetMeasurement> ref;
    if (models[i].reference >= 0) ref = measurements[static_cast<std::size_t>(models[i].reference)];
    auto* cost = new ceres::AutoDiffCostFunction<TargetResidual, 3, 3, 3, 2, 2, 2, 2, kGeometrySize,
                                                 tof::kRangeErrorParameters>(
        new TargetResidual(o, ref, R0, arm.geometry.wrist_tool, config.cyclic_period, models[i].W, models[i].B));
    problem.AddResidualBlock(cost, robust ? new ceres::HuberLoss(config.huber_delta_mm) : nullptr, p.omega, p.t,
                             p.servo[0], p.servo[1], p.servo[2], p.servo[3], p.geometry, p.range);
  }
  return uses_tool;
}

// The target residuals (mm) and their Jacobian at the model (`X_CB`, `arm` and, when given,
// the range-error terms `range`), without the robust loss, over the columns RefineCalibration
// estimates, each named as RefinementInformation::parameters (and "range_offset", "range_sin",
// "range_cos" for the range-error terms the config estimates, when `range` is given).
struct TargetJacobian {
  Eigen::MatrixXd J;
  Eigen::VectorXd residuals;
  std::vector<std::string> parameters;
  std::vector<std::size_t> measurement;  ///< the measurement of each three rows
  std::optional<Eigen::Index> column(const std::string& name) const {
    const auto it = std::find(parameters.begin(), parameters.end(), name);
    if (it == parameters.end()) return std::nullopt;
    return static_cast<Eigen::Index>(it - parameters.begin());
  }
};

TargetJacobian JacobianAt(const std::vector<TargetMeasurement>& at, const common::RigidTransform& X_CB,
                          const arm::ArmModel& arm, const double* range,
                          const std::array<bool, arm::kKinematicJointCount>& calibrate_joint,
                          const RefinementConfig& config) {
  // Every block free and without a manifold: the Jacobian's columns are then every scalar of
  // the blocks in order, and the held ones are dropped below (as RefineCalibration holds them).
  Parameters p;
  ceres::Problem problem;
  const bool uses_tool = AddTargetResiduals(at, X_CB, arm, config, false, p, problem);
  const bool with_range = range != nullptr && config.range_model != tof::RangeModel::kNone;
  if (range != nullptr) std::copy(range, range + tof::kRangeErrorParameters, p.range);
  ceres::Problem::EvaluateOptions options;
  options.parameter_blocks = {p.omega, p.t, p.servo[0], p.servo[1], p.servo[2], p.servo[3], p.geometry};
  if (with_range) options.parameter_blocks.push_back(p.range);
  options.apply_loss_function = false;
  options.num_threads = 1;
  ceres::CRSMatrix crs;
  std::vector<double> residuals;
  problem.Evaluate(options, nullptr, &residuals, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) J(r, crs.cols[k]) = crs.values[k];
  }
  TargetJacobian out;
  out.residuals = Eigen::Map<const Eigen::VectorXd>(residuals.data(), static_cast<Eigen::Index>(residuals.size()));
  const bool has_tool = arm.geometry.tool_target.has_value();
  for (std::size_t i = 0; i < at.size(); ++i) {
    if (at[i].target != arm::Target::kTool || has_tool) out.measurement.push_back(i);
  }
  // The columns RefineCalibration estimates.
  std::vector<int> keep;
  auto add = [&](int column, const std::string& name) {
    keep.push_back(column);
    out.parameters.push_back(name);
  };
  for (int i = 0; i < 3; ++i) add(i, std::string("rotation_") + "xyz"[i]);
  for (int i = 0; i < 3; ++i) add(3 + i, std::string("translation_") + "xyz"[i]);
  if (calibrate_joint[0]) add(6, "base_gain");
  for (int j = 1; j < arm::kKinematicJointCount; ++j) {
    const bool observable = j < 3 || uses_tool;
    if (!calibrate_joint[j] || !observable) continue;
    const std::string name(arm::JointName(static_cast<arm::Joint>(j)));
    add(6 + 2 * j, name + "_gain");
    add(7 + 2 * j, name + "_offset");
  }
  if (config.refine_geometry) {
    for (int i = 0; i < kGeometrySize; ++i) {
      if (i == 3 && !uses_tool) continue;
      add(14 + i, kGeometryNames[i]);
    }
  }
  if (with_range) {
    for (int i = 0; i < tof::RangeModelTerms(config.range_model); ++i) add(14 + kGeometrySize + i, kRangeNames[i]);
  }
  out.J.resize(J.rows(), static_cast<Eigen::Index>(keep.size()));
  for (std::size_t c = 0; c < keep.size(); ++c) out.J.col(static_cast<Eigen::Index>(c)) = J.col(keep[c]);
  return out;
}

}  // namespace

RefinementResult RefineCalibration(const std::vector<TargetMeasurement>& observations,
                                   const common::RigidTransform& X_CB_start,
                                   const arm::ArmModel& arm_start,
                                   const std::array<bool, arm::kKinematicJointCount>& calibrate_joint,
                                   const RefinementConfig& config) {
  config.Validate();
  if (observations.empty()) throw std::invalid_argument("RefineCalibration: no observations");
  Parameters p;
  ceres::Problem problem;
  const bool uses_tool = AddTargetResiduals(observations, X_CB_start, arm_start, config, true, p, problem);
  const bool has_tool = arm_start.geometry.tool_target.has_value();
  const common::Matrix3 R0 = X_CB_start.linear();
  if (config.geometry_prior) {
    auto* prior = new GeometryPrior;
    const arm::ArmGeometry& g0 = *config.geometry_prior;
    prior->g0 = {g0.shoulder_elbow, g0.elbow_wrist, g0.target_offset, g0.tool_target.value_or(0.0)};
    const double w = config.prior_measurement_sigma / config.geometry_prior_sigma * 1e3;
    prior->weight = {w, w, w, uses_tool && g0.tool_target ? w : 0.0};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GeometryPrior, kGeometrySize, kGeometrySize>(prior),
                             nullptr, p.geometry);
  }
  // The range-error model: every term held at 0 unless the config estimates it.
  if (config.range_model == tof::RangeModel::kNone) {
    problem.SetParameterBlockConstant(p.range);
  } else if (config.range_model == tof::RangeModel::kOffset) {
    problem.SetManifold(p.range, new ceres::SubsetManifold(tof::kRangeErrorParameters, {1, 2}));
  }
  // Gauge: the base offset stays put (see the header).
  if (calibrate_joint[0]) {
    problem.SetManifold(p.servo[0], new ceres::SubsetManifold(2, {1}));
  } else {
    problem.SetParameterBlockConstant(p.servo[0]);
  }
  for (int j = 1; j < arm::kKinematicJointCount; ++j) {
    const bool observable = j < 3 || uses_tool;
    if (!calibrate_joint[j] || !observable) problem.SetParameterBlockConstant(p.servo[j]);
  }
  if (!config.refine_geometry) {
    problem.SetParameterBlockConstant(p.geometry);
  } else if (!uses_tool) {
    problem.SetManifold(p.geometry, new ceres::SubsetManifold(kGeometrySize, {3}));
  }

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = config.max_iterations;
  options.function_tolerance = config.function_tolerance;
  options.parameter_tolerance = config.parameter_tolerance;
  options.gradient_tolerance = 1e-14;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  RefinementResult result;
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.message = summary.message;
  result.arm = arm_start;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    result.arm.servos[j].gain_deg_per_us = p.servo[j][0];
    result.arm.servos[j].offset_deg = p.servo[j][1];
  }
  result.arm.geometry.shoulder_elbow = p.geometry[0];
  result.arm.geometry.elbow_wrist = p.geometry[1];
  result.arm.geometry.target_offset = p.geometry[2];
  if (has_tool) result.arm.geometry.tool_target = p.geometry[3];
  const Vector3 omega(p.omega[0], p.omega[1], p.omega[2]);
  const double angle = omega.norm();
  const common::Matrix3 dR =
      angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix()
                : common::Matrix3::Identity();
  result.X_CB = common::MakeTransform(dR * R0, Vector3(p.t[0], p.t[1], p.t[2]));
  tof::RangeCorrection& rc = result.range_correction;
  rc.model = config.range_model;
  rc.period = config.cyclic_period;
  rc.offset = p.range[0];
  rc.cyclic_sin = p.range[1];
  rc.cyclic_cos = p.range[2];

  double sum2 = 0;
  int used = 0;
  for (const TargetMeasurement& o : observations) {
    const auto predicted = arm::PredictTarget(result.arm, result.X_CB, o.pulses, o.target);
    if (!predicted) continue;
    const double e = (*predicted - rc.Correct(o.p_CT)).norm() * 1e3;
    sum2 += e * e;
    result.residual_max_mm = std::max(result.residual_max_mm, e);
    ++used;
  }
  result.observations = used;
  result.residual_rms_mm = used > 0 ? std::sqrt(sum2 / used) : 0.0;

  if (config.compute_covariance && result.converged) {
    const TargetJacobian tj =
        JacobianAt(observations, result.X_CB, result.arm, p.range, calibrate_joint, config);
    const Eigen::Index n = tj.J.cols();
    // The estimator linearised at the solution: Huber's weight w per measurement (ρ'(|r|²)),
    // A = Σ w Jᵢᵀ Jᵢ plus the geometry prior's rows.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), meat = Eigen::MatrixXd::Zero(n, n);
    const double delta2 = config.huber_delta_mm * config.huber_delta_mm;
    const std::size_t m = tj.measurement.size();
    std::vector<double> weight(m);
    for (std::size_t b = 0; b < m; ++b) {
      const double s = tj.residuals.segment<3>(static_cast<Eigen::Index>(3 * b)).squaredNorm();
      weight[b] = s <= delta2 ? 1.0 : std::sqrt(delta2 / s);
    }
    // The residuals and the Jacobian are weighted (r' = W r, J' = W J: ResidualModelsOf). Each
    // residual block b is a linear function of the measurement errors: W_b δp_b, less
    // W_b B_b δp_ref with a reference. So the estimate moves by A⁻¹ Σ_m g_m δp_m with
    // g_m = Σ_b w_b J_bᵀ M_bm (M_bm = W_b, or −W_b B_b for the reference), and the meat is
    // Σ_m g_m Σ_m g_mᵀ plus, between two measurements m ≠ k of one capture, v (g_m r̂_m)(g_k r̂_k)ᵀ
    // (the common-mode range offset v along each unit ray r̂; each Σ_m holds its own share). χ² is
    // over the blocks with the unweighted r = W⁻¹ r' and their noise covariance.
    const std::vector<ResidualModel> models = ResidualModelsOf(observations, config);
    const std::size_t measurements = observations.size();
    std::vector<Eigen::MatrixXd> g(measurements, Eigen::MatrixXd::Zero(n, 3));
    bool every_sigma = true;
    double chi2 = 0;
    for (std::size_t b = 0; b < m; ++b) {
      const std::size_t own = tj.measurement[b];
      const ResidualModel& model = models[own];
      const auto Ji = tj.J.middleRows(static_cast<Eigen::Index>(3 * b), 3);
      const double w = weight[b];
      A += w * Ji.transpose() * Ji;
      const Eigen::MatrixXd gb = w * Ji.transpose() * model.W;
      g[own] += gb;
      if (model.reference >= 0) g[static_cast<std::size_t>(model.reference)] -= gb * model.B;
      const common::Matrix3 cov_mm2 = model.noise_covariance * 1e6;
      const Eigen::LLT<common::Matrix3> llt(cov_mm2);
      if (!HasCovariance(observations[own]) || llt.info() != Eigen::Success) {
        every_sigma = false;
        continue;
      }
      const Vector3 r = model.W.inverse() * tj.residuals.segment<3>(static_cast<Eigen::Index>(3 * b));
      chi2 += r.dot(llt.solve(r));
    }
    std::vector<Eigen::VectorXd> along_ray(measurements);
    for (std::size_t k = 0; k < measurements; ++k) {
      meat += g[k] * (observations[k].covariance_CT * 1e6) * g[k].transpose();
      along_ray[k] = g[k] * observations[k].p_CT.normalized();
    }
    for (std::size_t k = 0; k < measurements; ++k) {
      const TargetMeasurement& mk = observations[k];
      if (mk.capture < 0 || !(mk.common_mode_range_variance > 0)) continue;
      for (std::size_t c = 0; c < measurements; ++c) {
        if (c == k || observations[c].capture != mk.capture) continue;
        meat += (mk.common_mode_range_variance * 1e6) * along_ray[k] * along_ray[c].transpose();
      }
    }
    if (config.geometry_prior) {
      const double w = config.prior_measurement_sigma / config.geometry_prior_sigma * 1e3;
      for (const char* name : kGeometryNames) {
        if (const auto c = tj.column(name); c && (std::string(name) != "tool_target" || config.geometry_prior->tool_target)) {
          A(*c, *c) += w * w;
        }
      }
    }
    // A⁻¹ as a pseudo-inverse on A's Jacobi-scaled eigenvectors (the columns' units differ by
    // orders of magnitude), dropping directions below 1e-14 of the largest as Ceres' covariance
    // does.
    const Eigen::VectorXd d = A.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(d.asDiagonal() * A * d.asDiagonal());
    if (eigen.info() == Eigen::Success && eigen.eigenvalues().maxCoeff() > 0) {
      const Eigen::VectorXd& lambda = eigen.eigenvalues();
      Eigen::VectorXd inverse = Eigen::VectorXd::Zero(n);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (lambda[i] > 1e-14 * lambda.maxCoeff()) inverse[i] = 1 / lambda[i];
      }
      const Eigen::MatrixXd V = eigen.eigenvectors();
      const Eigen::MatrixXd A_inv = d.asDiagonal() * V * inverse.asDiagonal() * V.transpose() * d.asDiagonal();
      const int dof = std::max<int>(1, static_cast<int>(3 * m) - static_cast<int>(n));
      Eigen::MatrixXd C;
      if (every_sigma && !tj.measurement.empty()) {
        C = A_inv * meat * A_inv;
        result.sigma_source = RefinementResult::SigmaSource::kMeasurementNoise;
        result.variance_factor = chi2 / dof;
      } else {
        // Unit-variance residuals assumed; scaled by the residuals' own variance.
        C = A_inv * (2.0 * summary.final_cost / dof);
        result.sigma_source = RefinementResult::SigmaSource::kResidualScatter;
      }
      auto sigma = [&](const std::string& name) {
        const auto c = tj.column(name);
        return c ? std::sqrt(std::max(0.0, C(*c, *c))) : 0.0;
      };
      RefinementSigmas& out = result.sigmas;
      for (int i = 0; i < 3; ++i) {
        out.rotation_deg[i] = common::RadToDeg(sigma(std::string("rotation_") + "xyz"[i]));
        out.translation_mm[i] = 1e3 * sigma(std::string("translation_") + "xyz"[i]);
      }
      for (int j = 0; j < arm::kKinematicJointCount; ++j) {
        const std::string name(arm::JointName(static_cast<arm::Joint>(j)));
        out.gain_deg_per_us[j] = sigma(name + "_gain");
        out.offset_deg[j] = sigma(name + "_offset");
      }
      out.shoulder_elbow_mm = 1e3 * sigma("shoulder_elbow");
      out.elbow_wrist_mm = 1e3 * sigma("elbow_wrist");
      out.target_offset_mm = 1e3 * sigma("target_offset");
      out.tool_target_mm = 1e3 * sigma("tool_target");
      for (int i = 0; i < tof::RangeModelTerms(config.range_model); ++i) rc.sigma[i] = sigma(kRangeNames[i]);
      result.covariance_ok = true;
    }
  }
  return result;
}

RefinementInformation InformationOf(const std::vector<TargetMeasurement>& at, const common::RigidTransform& X_CB,
                                    const arm::ArmModel& arm,
                                    const std::array<bool, arm::kKinematicJointCount>& calibrate_joint,
                                    const RefinementConfig& config) {
  config.Validate();
  if (at.empty()) throw std::invalid_argument("InformationOf: no measurements");
  // The range-error block stays outside the Jacobian: the design is for the arm's parameters.
  const TargetJacobian tj = JacobianAt(at, X_CB, arm, nullptr, calibrate_joint, config);
  return {tj.J.transpose() * tj.J, tj.parameters};
}

}  // namespace tofarm::calib
