#include "tofarm/calib/refinement.h"

#include <gtest/gtest.h>

#include <random>

#include <ceres/jet.h>

#include "synthetic.h"

namespace tofarm::calib {
namespace {

std::vector<TargetMeasurement> Observations(const CalibrationData& data) {
  std::vector<TargetMeasurement> obs;
  for (const PoseObservation& pose : data.poses) {
    if (pose.role == PoseRole::kValidation) continue;
    for (int k = 0; k < arm::kTargetCount; ++k) {
      if (pose.p_CT[k]) obs.push_back({pose.pulses, static_cast<arm::Target>(k), *pose.p_CT[k]});
    }
  }
  return obs;
}

// Every target alike, on its own: the refinement before its covariance weighting and the
// tool–wrist correlation became the defaults (the tests below compare against it).
RefinementConfig Isotropic() {
  RefinementConfig c;
  c.weighting = RefinementConfig::Weighting::kIsotropic;
  c.tool_wrist_correlation = 0;
  return c;
}

// The refinement's residuals call the arm's one FK on Ceres Jets: its values equal the double
// FK's and its derivatives are the FK's (central differences).
TEST(RefinementTest, ForwardKinematicsOnJetsMatchesTheDoubleVersion) {
  using Jet = ceres::Jet<double, 4>;
  const arm::ArmGeometry g = arm::Al5dPreset().geometry;
  const arm::JointAngles q{0.3, 1.2, -1.9, 0.4};
  const Jet base(q.base, 0), shoulder(q.shoulder, 1), elbow(q.elbow, 2), wrist(q.wrist, 3);
  const arm::ArmPointsT<Jet> pj =
      arm::ForwardKinematicsT(arm::GeometryAs<Jet>(g), base, shoulder, elbow, wrist);
  const arm::ArmPoints p = arm::ForwardKinematics(g, q);
  constexpr double h = 1e-6;
  for (const arm::Target t : arm::kAllTargets) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR((*pj.target(t))[i].a, (*p.target(t))[i], 1e-15);
      for (int k = 0; k < 4; ++k) {
        arm::JointAngles lo = q, hi = q;
        double* l[4] = {&lo.base, &lo.shoulder, &lo.elbow, &lo.wrist};
        double* u[4] = {&hi.base, &hi.shoulder, &hi.elbow, &hi.wrist};
        *l[k] -= h;
        *u[k] += h;
        const double numeric = ((*arm::ForwardKinematics(g, hi).target(t))[i] -
                                (*arm::ForwardKinematics(g, lo).target(t))[i]) / (2 * h);
        EXPECT_NEAR((*pj.target(t))[i].v[k], numeric, 1e-8);
      }
    }
  }
}

TEST(RefinementTest, PredictTargetMatchesForwardKinematics) {
  const testing::Truth t = testing::MakeTruth(31);
  const arm::PulseWidths pulses = {1600, 1400, 1700, 1300, 1500};
  const auto p = TargetsOf(arm::TransformPoints(
      t.X_CB, arm::ForwardKinematics(t.arm.geometry, arm::AnglesFromPulses(t.arm, pulses))));
  for (int k = 0; k < arm::kTargetCount; ++k) {
    EXPECT_LT((*arm::PredictTarget(t.arm, t.X_CB, pulses, static_cast<arm::Target>(k)) - *p[k]).norm(), 1e-12);
  }
}

TEST(RefinementTest, ConvergesFromPerturbedStartsToTheTruth) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    const arm::ArmModel nominal = arm::Al5dPreset();
    const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(seed), nominal);
    const CalibrationData data = testing::Synthesize(truth, 0.0, seed);
    // Start: nominal maps (up to ±8% and ±8° off), X_CB turned 5° and shifted 30 mm.
    common::RigidTransform start = truth.X_CB;
    start.linear() = Eigen::AngleAxisd(common::DegToRad(5), common::Vector3(1, 2, 3).normalized()) * start.linear();
    start.translation() += common::Vector3(0.03, -0.02, 0.01);
    arm::ArmModel arm_start = nominal;
    arm_start.geometry.shoulder_elbow += 0.004;
    const RefinementResult r = RefineCalibration(Observations(data), start, arm_start, {true, true, true, true});
    EXPECT_TRUE(r.converged) << r.message;
    EXPECT_GT(r.initial_cost, 1e3 * std::max(r.final_cost, 1e-9));
    EXPECT_LT(r.residual_max_mm, 1e-5);
    EXPECT_LT((r.X_CB.translation() - truth.X_CB.translation()).norm(), 1e-6);
    EXPECT_LT(Eigen::AngleAxisd(r.X_CB.linear().transpose() * truth.X_CB.linear()).angle(), 1e-7);
    for (int j = 0; j < arm::kKinematicJointCount; ++j) {
      EXPECT_NEAR(r.arm.servos[j].gain_deg_per_us, truth.arm.servos[j].gain_deg_per_us, 1e-8);
      EXPECT_NEAR(r.arm.servos[j].offset_deg, truth.arm.servos[j].offset_deg, 1e-6);
    }
    EXPECT_NEAR(r.arm.geometry.shoulder_elbow, truth.arm.geometry.shoulder_elbow, 1e-8);
  }
}

TEST(RefinementTest, CovarianceScalesWithTheNoise) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(7), nominal);
  double sigma_small = 0, sigma_large = 0;
  for (double noise : {0.2e-3, 0.8e-3}) {
    const CalibrationData data = testing::Synthesize(truth, noise, 99);
    const RefinementResult r = RefineCalibration(Observations(data), truth.X_CB, nominal, {true, true, true, true});
    ASSERT_TRUE(r.converged);
    ASSERT_TRUE(r.covariance_ok);
    (noise < 0.5e-3 ? sigma_small : sigma_large) = r.sigmas.gain_deg_per_us[1];
    EXPECT_GT(r.sigmas.translation_mm.minCoeff(), 0.0);
    EXPECT_EQ(r.sigmas.offset_deg[0], 0.0);  // the gauge: held
    // The truth is within a few sigma of the estimate.
    EXPECT_LT(std::abs(r.arm.servos[1].gain_deg_per_us - truth.arm.servos[1].gain_deg_per_us),
              5 * r.sigmas.gain_deg_per_us[1]);
  }
  EXPECT_NEAR(sigma_large / sigma_small, 4.0, 1.2);
}

// Issue #16: with the measurements' own 1σ (here anisotropic, three times larger along C's z
// than across, as a ToF camera's range noise), the reported 1σ are the noise propagated through
// the fit: they agree with the scatter of the estimates over noise seeds, also when every
// measurement carries a fixed bias as well (the same in every seed, as a centroid's bias on an
// oblique disc), which the residual-scaled 1σ count as noise. The variance factor shows the bias.
TEST(RefinementTest, MeasurementSigmasGiveTheScatterOverNoiseSeeds) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(7), nominal);
  const std::vector<TargetMeasurement> exact = Observations(testing::Synthesize(truth, 0.0, 1));
  const common::Vector3 sigma(0.1e-3, 0.1e-3, 0.3e-3);
  std::mt19937 bias_rng(3);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<common::Vector3> bias;
  for (std::size_t i = 0; i < exact.size(); ++i) bias.push_back(0.3e-3 * common::Vector3(unit(bias_rng), unit(bias_rng), unit(bias_rng)));
  constexpr int kSeeds = 40;
  // Quantities: shoulder gain, elbow offset, wrist gain, base point z.
  std::vector<double> value[4];
  double reported2[4] = {}, scaled2[4] = {}, variance_factor = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    std::mt19937 rng(100 + seed);
    std::vector<TargetMeasurement> obs = exact;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      obs[i].p_CT += bias[i] + sigma.cwiseProduct(common::Vector3(unit(rng), unit(rng), unit(rng)));
      obs[i].covariance_CT = sigma.cwiseAbs2().asDiagonal();
    }
    std::vector<TargetMeasurement> without = obs;
    for (TargetMeasurement& o : without) o.covariance_CT.setZero();
    const RefinementResult r = RefineCalibration(obs, truth.X_CB, nominal, {true, true, true, true}, Isotropic());
    const RefinementResult s = RefineCalibration(without, truth.X_CB, nominal, {true, true, true, true}, Isotropic());
    ASSERT_TRUE(r.covariance_ok && s.covariance_ok);
    ASSERT_EQ(r.sigma_source, RefinementResult::SigmaSource::kMeasurementNoise);
    ASSERT_EQ(s.sigma_source, RefinementResult::SigmaSource::kResidualScatter);
    // The estimate itself does not depend on the 1σ.
    EXPECT_EQ(r.arm.servos[1].gain_deg_per_us, s.arm.servos[1].gain_deg_per_us);
    value[0].push_back(r.arm.servos[1].gain_deg_per_us);
    value[1].push_back(r.arm.servos[2].offset_deg);
    value[2].push_back(r.arm.servos[3].gain_deg_per_us);
    value[3].push_back(r.X_CB.translation().z());
    const double rs[4] = {r.sigmas.gain_deg_per_us[1], r.sigmas.offset_deg[2], r.sigmas.gain_deg_per_us[3],
                          r.sigmas.translation_mm.z() * 1e-3};
    const double ss[4] = {s.sigmas.gain_deg_per_us[1], s.sigmas.offset_deg[2], s.sigmas.gain_deg_per_us[3],
                          s.sigmas.translation_mm.z() * 1e-3};
    for (int q = 0; q < 4; ++q) {
      reported2[q] += rs[q] * rs[q] / kSeeds;
      scaled2[q] += ss[q] * ss[q] / kSeeds;
    }
    variance_factor += r.variance_factor / kSeeds;
  }
  for (int q = 0; q < 4; ++q) {
    double mean = 0, s2 = 0;
    for (const double x : value[q]) mean += x / kSeeds;
    for (const double x : value[q]) s2 += (x - mean) * (x - mean) / (kSeeds - 1);
    const double ratio = std::sqrt(s2 / reported2[q]);
    // 40 seeds know a standard deviation to about 11 %.
    EXPECT_GT(ratio, 0.75) << q;
    EXPECT_LT(ratio, 1.33) << q;
    // The residual-scaled 1σ are larger by the bias's share of the residuals.
    EXPECT_GT(std::sqrt(scaled2[q] / reported2[q]), 1.3) << q;
  }
  // The residuals are the noise and the bias: per axis (b² + σ²) / σ², 10, 10 and 2 for x, y, z,
  // so χ²/dof ≈ 7.3 (a little less: the fit absorbs some of the bias).
  EXPECT_GT(variance_factor, 5.0);
  EXPECT_LT(variance_factor, 8.0);
}

// Issue #16: weighting each target by its own covariance plus a systematic floor. With a floor
// far above the noise the weights are the identity (scaled), so the fit is the isotropic one;
// with anisotropic noise (ten times larger along C's z, as a ToF camera's range noise) and a
// small floor, the weighted fit scatters less over noise seeds than the isotropic one, and its
// reported 1σ (the noise propagated through the weighted fit) are smaller and still agree
// with that scatter.
TEST(RefinementTest, CovarianceWeightingWithAHugeFloorIsTheIsotropicFit) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(5), nominal);
  std::vector<TargetMeasurement> obs = Observations(testing::Synthesize(truth, 0.2e-3, 4));
  for (TargetMeasurement& o : obs) o.covariance_CT = common::Vector3(0.02e-3, 0.02e-3, 0.2e-3).cwiseAbs2().asDiagonal();
  RefinementConfig weighted;
  weighted.weighting = RefinementConfig::Weighting::kCovariance;
  weighted.bias_floor_mm = 1e4;
  const RefinementResult iso = RefineCalibration(obs, truth.X_CB, nominal, {true, true, true, true}, Isotropic());
  const RefinementResult w = RefineCalibration(obs, truth.X_CB, nominal, {true, true, true, true}, weighted);
  ASSERT_TRUE(iso.converged && w.converged);
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    EXPECT_NEAR(w.arm.servos[j].gain_deg_per_us, iso.arm.servos[j].gain_deg_per_us, 1e-9) << j;
    EXPECT_NEAR(w.arm.servos[j].offset_deg, iso.arm.servos[j].offset_deg, 1e-6) << j;
    EXPECT_NEAR(w.sigmas.gain_deg_per_us[j], iso.sigmas.gain_deg_per_us[j], 1e-3 * iso.sigmas.gain_deg_per_us[j] + 1e-15);
  }
  EXPECT_NEAR(w.variance_factor, iso.variance_factor, 1e-6 * iso.variance_factor);
}

TEST(RefinementTest, CovarianceWeightingScattersLessWithAnisotropicNoise) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(7), nominal);
  const std::vector<TargetMeasurement> exact = Observations(testing::Synthesize(truth, 0.0, 1));
  const common::Vector3 sigma(0.03e-3, 0.03e-3, 0.3e-3);
  std::normal_distribution<double> unit(0.0, 1.0);
  RefinementConfig weighted;
  weighted.weighting = RefinementConfig::Weighting::kCovariance;
  weighted.bias_floor_mm = 0.01;
  constexpr int kSeeds = 30;
  // Quantities: shoulder gain, elbow offset, wrist gain; [0] isotropic, [1] weighted.
  std::vector<double> value[2][3];
  double reported2[2][3] = {};
  for (int seed = 0; seed < kSeeds; ++seed) {
    std::mt19937 rng(200 + seed);
    std::vector<TargetMeasurement> obs = exact;
    for (TargetMeasurement& o : obs) {
      o.p_CT += sigma.cwiseProduct(common::Vector3(unit(rng), unit(rng), unit(rng)));
      o.covariance_CT = sigma.cwiseAbs2().asDiagonal();
    }
    for (int k = 0; k < 2; ++k) {
      const RefinementResult r = RefineCalibration(obs, truth.X_CB, nominal, {true, true, true, true},
                                                   k == 0 ? Isotropic() : weighted);
      ASSERT_TRUE(r.converged && r.covariance_ok);
      value[k][0].push_back(r.arm.servos[1].gain_deg_per_us);
      value[k][1].push_back(r.arm.servos[2].offset_deg);
      value[k][2].push_back(r.arm.servos[3].gain_deg_per_us);
      const double rs[3] = {r.sigmas.gain_deg_per_us[1], r.sigmas.offset_deg[2], r.sigmas.gain_deg_per_us[3]};
      for (int q = 0; q < 3; ++q) reported2[k][q] += rs[q] * rs[q] / kSeeds;
    }
  }
  for (int q = 0; q < 3; ++q) {
    double scatter2[2];
    for (int k = 0; k < 2; ++k) {
      double mean = 0, s2 = 0;
      for (const double x : value[k][q]) mean += x / kSeeds;
      for (const double x : value[k][q]) s2 += (x - mean) * (x - mean) / (kSeeds - 1);
      scatter2[k] = s2;
      // 30 seeds know a standard deviation to about 13 %.
      EXPECT_GT(std::sqrt(s2 / reported2[k][q]), 0.7) << k << " " << q;
      EXPECT_LT(std::sqrt(s2 / reported2[k][q]), 1.4) << k << " " << q;
    }
    EXPECT_LT(scatter2[1], 0.8 * scatter2[0]) << q;
    EXPECT_LT(reported2[1][q], 0.8 * reported2[0][q]) << q;
  }
}

// Issue #16: an error the wrist and tool discs of one capture share (here growing with the
// wrist's pulse, as the gripper turning between them moves both centroids) makes the wrist gain
// wrong when every target counts on its own; measured from the wrist of its capture
// (tool_wrist_correlation 1) the tool's shared part cancels.
TEST(RefinementTest, ToolMeasuredFromTheWristCancelsTheirSharedError) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(9), nominal);
  const CalibrationData data = testing::Synthesize(truth, 0.0, 2);
  std::vector<TargetMeasurement> obs;
  for (int i = 0; i < static_cast<int>(data.poses.size()); ++i) {
    const PoseObservation& pose = data.poses[i];
    if (pose.role == PoseRole::kValidation) continue;
    const double shared = 0.3e-3 * (pose.pulses[3] - 1500) / 780;
    for (int k = 0; k < arm::kTargetCount; ++k) {
      if (!pose.p_CT[k]) continue;
      TargetMeasurement m{pose.pulses, static_cast<arm::Target>(k), *pose.p_CT[k]};
      m.capture = i;
      if (k >= 2) m.p_CT += common::Vector3(shared, -0.5 * shared, 0);
      obs.push_back(m);
    }
  }
  RefinementConfig relative = Isotropic();
  relative.tool_wrist_correlation = 1.0;
  const RefinementResult own = RefineCalibration(obs, truth.X_CB, nominal, {true, true, true, true}, Isotropic());
  const RefinementResult rel = RefineCalibration(obs, truth.X_CB, nominal, {true, true, true, true}, relative);
  ASSERT_TRUE(own.converged && rel.converged);
  auto wrist_gain_error = [&](const RefinementResult& r) {
    return std::abs(r.arm.servos[3].gain_deg_per_us / truth.arm.servos[3].gain_deg_per_us - 1);
  };
  EXPECT_GT(wrist_gain_error(own), 5e-4) << wrist_gain_error(rel);
  EXPECT_LT(wrist_gain_error(rel), 0.2 * wrist_gain_error(own)) << wrist_gain_error(own);
  RefinementConfig bad;
  bad.tool_wrist_correlation = 1.5;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

TEST(RefinementTest, WeightingNamesRoundTrip) {
  for (const auto w : {RefinementConfig::Weighting::kIsotropic, RefinementConfig::Weighting::kCovariance}) {
    EXPECT_EQ(WeightingFromName(WeightingName(w)), w);
  }
  EXPECT_FALSE(WeightingFromName("gls").has_value());
  RefinementConfig c;
  c.bias_floor_mm = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

// Issue #19: the refinement recovers a known range-error model (offset and cyclic terms at
// the SR4000's period) from measurements that carry it, within 4σ, using the arm's rigid
// geometry and its lengths known to 0.5 mm (the prior) as the reference; without the model
// the same data leave X_CB wrong.
TEST(RefinementTest, RecoversAKnownRangeErrorModel) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  tof::RangeCorrection truth_model;
  truth_model.model = tof::RangeModel::kCyclic;
  truth_model.offset = 0.004;
  truth_model.cyclic_sin = 0.005;
  truth_model.cyclic_cos = -0.002;
  for (std::uint32_t seed : {3u, 11u}) {
    const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(seed), nominal);
    CalibrationData data = testing::Synthesize(truth, 0.1e-3, seed);
    testing::AddRangeError(data, truth_model);
    RefinementConfig config;
    const RefinementResult plain = RefineCalibration(Observations(data), truth.X_CB, nominal, {true, true, true, true}, config);
    config.range_model = tof::RangeModel::kCyclic;
    config.geometry_prior = nominal.geometry;  // the truth's lengths, known to 0.5 mm
    const RefinementResult r = RefineCalibration(Observations(data), truth.X_CB, nominal, {true, true, true, true}, config);
    ASSERT_TRUE(r.converged) << r.message;
    ASSERT_TRUE(r.covariance_ok);
    const tof::RangeCorrection& e = r.range_correction;
    EXPECT_EQ(e.model, tof::RangeModel::kCyclic);
    const double est[3] = {e.offset, e.cyclic_sin, e.cyclic_cos};
    const double want[3] = {truth_model.offset, truth_model.cyclic_sin, truth_model.cyclic_cos};
    for (int i = 0; i < 3; ++i) {
      EXPECT_GT(e.sigma[i], 0.0);
      EXPECT_LT(e.sigma[i], 1e-3) << i;
      EXPECT_LT(std::abs(est[i] - want[i]), 4 * e.sigma[i]) << "term " << i << " seed " << seed;
    }
    const double t_err = (r.X_CB.translation() - truth.X_CB.translation()).norm();
    const double t_err_plain = (plain.X_CB.translation() - truth.X_CB.translation()).norm();
    EXPECT_LT(t_err, 0.5e-3);
    EXPECT_GT(t_err_plain, 2 * t_err);
  }
}

TEST(RefinementTest, WithoutTheModelTheRangeTermsStayZero) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(testing::MakeTruth(5), nominal);
  const CalibrationData data = testing::Synthesize(truth, 0.2e-3, 5);
  RefinementConfig config;
  config.range_model = tof::RangeModel::kOffset;
  const RefinementResult off = RefineCalibration(Observations(data), truth.X_CB, nominal, {true, true, true, true}, config);
  ASSERT_TRUE(off.covariance_ok);
  EXPECT_EQ(off.range_correction.cyclic_sin, 0.0);
  EXPECT_EQ(off.range_correction.cyclic_cos, 0.0);
  EXPECT_EQ(off.range_correction.sigma[1], 0.0);
  EXPECT_LT(std::abs(off.range_correction.offset), 4 * off.range_correction.sigma[0]);
  const RefinementResult none = RefineCalibration(Observations(data), truth.X_CB, nominal, {true, true, true, true});
  EXPECT_EQ(none.range_correction.model, tof::RangeModel::kNone);
  EXPECT_EQ(none.range_correction.offset, 0.0);
  EXPECT_EQ(none.range_correction.sigma[0], 0.0);
}

}  // namespace
}  // namespace tofarm::calib
