#include "tofarm/calib/pose_design.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "synthetic.h"
#include "tofarm/calib/estimator.h"

namespace tofarm::calib {
namespace {

ProcedureConfig Designed() {
  ProcedureConfig c;
  c.plan = PlanKind::kDesigned;
  return c;
}

std::vector<PlannedPose> FitPoses(const std::vector<PlannedPose>& plan) {
  std::vector<PlannedPose> fit;
  for (const PlannedPose& p : plan) {
    if (p.role == PoseRole::kBase || p.role == PoseRole::kSweep) fit.push_back(p);
  }
  return fit;
}

Eigen::VectorXd Variances(const arm::ArmModel& nominal, const std::vector<PlannedPose>& plan) {
  const Eigen::MatrixXd m = PlanInformation(nominal, plan).information;
  // Every entry a number (a NaN Jacobian would make every comparison below false).
  EXPECT_TRUE(m.allFinite());
  return m.ldlt().solve(Eigen::MatrixXd::Identity(m.rows(), m.cols())).diagonal();
}

TEST(PoseDesignTest, TheDesignedPlanIsTheSameEveryTimeAndHasItsOwnIdentity) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const std::vector<PlannedPose> a = PlanCalibration(nominal, Designed(), 1550);
  const std::vector<PlannedPose> b = PlanCalibration(nominal, Designed(), 1550);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].pulses, b[i].pulses) << i;
    EXPECT_EQ(a[i].role, b[i].role) << i;
    EXPECT_EQ(a[i].swept, b[i].swept) << i;
  }
  EXPECT_EQ(PlanId(nominal, Designed()), PlanId(nominal, Designed()));
  EXPECT_NE(PlanId(nominal, Designed()), PlanId(nominal, testing::PaperPlan()));
}

TEST(PoseDesignTest, EveryDesignedPosePassesThePlanChecksAndKeepsTheTargetsApart) {
  for (const bool tool : {true, false}) {
    arm::ArmModel nominal = arm::Al5dPreset();
    if (!tool) nominal.geometry.tool_target.reset();
    const ProcedureConfig config = Designed();
    const std::vector<PlannedPose> plan = PlanCalibration(nominal, config);
    EXPECT_NO_THROW(CheckPlan(nominal, config, plan));
    std::array<int, arm::kKinematicJointCount> per_phase{};
    for (const PlannedPose& p : FitPoses(plan)) {
      EXPECT_TRUE(TargetsDistinct(nominal, p.pulses));
      ++per_phase[p.role == PoseRole::kBase ? 0 : static_cast<int>(p.swept)];
      if (p.role == PoseRole::kBase) {  // the base alone turns: its circles need it
        for (int j = 1; j < arm::kJointCount; ++j) EXPECT_EQ(p.pulses[j], arm::kNeutralPulseUs);
      }
    }
    for (int j = 0; j < (tool ? 4 : 3); ++j) EXPECT_GE(per_phase[j], config.designed_min_poses) << j;
    if (!tool) {
      EXPECT_EQ(per_phase[3], 0);
    }
  }
}

// Allowed as many fit poses as the paper plan has, the design stops with fewer once every servo
// map parameter is known as well (for the same frames a pose); the default's cap, 24, stops
// earlier still (docs/calibration.md).
TEST(PoseDesignTest, FewerCapturesThanThePaperForNoLargerServoMapVariance) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  ProcedureConfig config = Designed();
  config.designed_max_fit_poses = 34;
  const std::vector<PlannedPose> designed = FitPoses(PlanCalibration(nominal, config));
  EXPECT_LE(FitPoses(PlanCalibration(nominal, Designed())).size(), 24u);
  const std::vector<PlannedPose> paper = FitPoses(PlanCalibration(nominal, testing::PaperPlan()));
  EXPECT_LT(designed.size(), paper.size());
  const Eigen::VectorXd d = Variances(nominal, designed), p = Variances(nominal, paper);
  const std::vector<std::string> names = PlanInformation(nominal, paper).parameters;
  ASSERT_EQ(d.size(), p.size());
  int maps = 0;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const std::string& name = names[static_cast<std::size_t>(i)];
    const bool map = name != "target_offset" &&
                     (name.find("_gain") != std::string::npos || name.find("_offset") != std::string::npos);
    if (!map) continue;
    ++maps;
    EXPECT_LE(d[i], p[i]) << name;
  }
  EXPECT_EQ(maps, 7);  // the base gain, and gain and offset of shoulder, elbow and wrist
}

TEST(PoseDesignTest, InformationGrowsWithPosesAndKnowsItsParameters) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const std::vector<PlannedPose> paper = FitPoses(PlanCalibration(nominal, testing::PaperPlan()));
  const RefinementInformation all = PlanInformation(nominal, paper);
  // rotation 3, translation 3, base gain, 3 × (gain, offset), 4 lengths
  EXPECT_EQ(all.parameters.size(), 17u);
  EXPECT_EQ(all.information.rows(), 17);
  const std::vector<PlannedPose> half(paper.begin(), paper.begin() + static_cast<long>(paper.size() / 2));
  const Eigen::MatrixXd difference = all.information - PlanInformation(nominal, half).information;
  // Adding poses adds a positive semi-definite term.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(difference);
  EXPECT_GE(eigen.eigenvalues().minCoeff(), -1e-6 * all.information.norm());
  // Without a tool target the wrist and tool_target are not estimated.
  arm::ArmModel three = nominal;
  three.geometry.tool_target.reset();
  EXPECT_EQ(PlanInformation(three, FitPoses(PlanCalibration(three, testing::PaperPlan()))).parameters.size(), 14u);
}

TEST(PoseDesignTest, TheEstimatorRecoversTheTruthFromDesignedPoses) {
  const testing::Truth raw = testing::MakeTruth(3);
  arm::ArmModel nominal = arm::Al5dPreset();
  const testing::Truth truth = testing::InNominalBaseGauge(raw, nominal);
  const EstimateResult r = EstimateCalibration(testing::Synthesize(raw, 0.0, 3, Designed()), nominal);
  ASSERT_TRUE(r.accepted) << (r.refusals.empty() ? "" : r.refusals[0]);
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    EXPECT_NEAR(r.calibration.arm.servos[j].offset_deg, truth.arm.servos[j].offset_deg, 1e-3) << j;
    EXPECT_NEAR(r.calibration.arm.servos[j].gain_deg_per_us, truth.arm.servos[j].gain_deg_per_us, 2e-6) << j;
  }
}

// The 1σ the refinement reports (its own propagation of each target's covariance through the
// fit as it is made: isotropic by default) for discs measured as the camera measures them,
// 0.12 mm along the view ray and 0.006 mm across it (calibration_bench's default scene, 50
// frames), the camera 1 m in front of the discs' side, on the plan's fit poses at the nominal
// arm (noise-free positions: the fit stays at the start and only the propagation counts).
RefinementSigmas RangeNoiseSigmas(const arm::ArmModel& nominal, const ProcedureConfig& config) {
  const common::RigidTransform X_CB =
      common::MakeTransform(common::Matrix3::Identity(), -common::Vector3(0.1, 1.0, 0.15));
  std::vector<TargetMeasurement> at;
  const int n = nominal.geometry.tool_target ? 4 : 3;
  for (const PlannedPose& p : FitPoses(PlanCalibration(nominal, config))) {
    for (int k = 0; k < n; ++k) {
      const auto target = static_cast<arm::Target>(k);
      TargetMeasurement m{p.pulses, target, *arm::PredictTarget(nominal, X_CB, p.pulses, target)};
      const common::Vector3 ray = m.p_CT.normalized();
      const common::Matrix3 along = ray * ray.transpose();
      m.covariance_CT = 1e-6 * (0.12 * 0.12 * along + 0.006 * 0.006 * (common::Matrix3::Identity() - along));
      at.push_back(m);
    }
  }
  const RefinementResult r = RefineCalibration(at, X_CB, nominal, {true, true, true, true}, RefinementConfig{});
  EXPECT_TRUE(r.covariance_ok);
  EXPECT_EQ(r.sigma_source, RefinementResult::SigmaSource::kMeasurementNoise);
  return r.sigmas;
}

// The base rotation alone tells the base axis's tilt in the arm plane from the shoulder's
// offset (at one yaw the two turn the arm alike), and the base gain from where the arm points,
// both mostly along the noisy view ray and in proportion to the yaw turned: the designed
// plan's default span (±375 µs) gives both a smaller 1σ than the paper's ±300 µs (here the
// shoulder offset's 0.035° → 0.027°, the base gain's 4.7e-5 → 3.4e-5 °/µs; docs/calibration.md,
// "The shoulder offset and the base rotation"). The paper plan keeps the paper's ±300 µs.
TEST(PoseDesignTest, TheWiderBaseRotationTellsTheShoulderOffsetFromTheAxisTilt) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const ProcedureConfig wide = Designed();
  ProcedureConfig narrow = wide;
  narrow.designed_base_half_span_us = 300;
  const RefinementSigmas w = RangeNoiseSigmas(nominal, wide), c = RangeNoiseSigmas(nominal, narrow);
  EXPECT_LT(w.offset_deg[1], 0.85 * c.offset_deg[1]);
  EXPECT_LT(w.gain_deg_per_us[0], 0.85 * c.gain_deg_per_us[0]);
  double lowest = 1e9, highest = -1e9;
  for (const PlannedPose& p : FitPoses(PlanCalibration(nominal, wide))) {
    if (p.role != PoseRole::kBase) continue;
    lowest = std::min(lowest, p.pulses[0]);
    highest = std::max(highest, p.pulses[0]);
  }
  EXPECT_EQ(lowest, arm::kNeutralPulseUs - wide.designed_base_half_span_us);
  EXPECT_EQ(highest, arm::kNeutralPulseUs + wide.designed_base_half_span_us);
  const std::pair<double, double> paper = testing::PaperPlan().MinBaseRotationRange();
  EXPECT_EQ(paper.first, -300);
  EXPECT_EQ(paper.second, 300);
  // Near the base servo's end (500 µs, approached from 40 µs below) the designed rotation
  // narrows, to no less than the paper's; the paper plan's does not depend on the centre.
  const arm::ServoMap& base = nominal.servo(arm::Joint::kBase);
  EXPECT_EQ(wide.BaseRotationRange(base, 1500), std::make_pair(-375.0, 375.0));
  EXPECT_EQ(wide.BaseRotationRange(base, 900), std::make_pair(-360.0, 360.0));
  EXPECT_EQ(wide.BaseRotationRange(base, 840), std::make_pair(-300.0, 300.0));
  EXPECT_EQ(wide.BaseRotationRange(base, 2160), std::make_pair(-340.0, 340.0));
  EXPECT_EQ(wide.MinBaseRotationRange(), std::make_pair(-300.0, 300.0));
  EXPECT_EQ(testing::PaperPlan().BaseRotationRange(base, 840), std::make_pair(-300.0, 300.0));
  // Facing at 374 µs (an arm turned away): the designed plan leaves out what turns the discs
  // more than 60° from there (0.09°/µs: beyond 1040.7 µs); without a probe, or the paper plan,
  // nothing.
  EXPECT_FALSE(wide.TurnsTooFarFromFacing(nominal, 1040, 374));
  EXPECT_TRUE(wide.TurnsTooFarFromFacing(nominal, 1041, 374));
  EXPECT_FALSE(wide.TurnsTooFarFromFacing(nominal, 2000, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(testing::PaperPlan().TurnsTooFarFromFacing(nominal, 2000, 374));
}

// The tool disc's centroid error changes as the gripper turns beside it, so the designed plan
// turns the wrist less in the shoulder's and elbow's sweeps (designed_wrist_fraction of its
// half span) than the other joints (designed_others_fraction); the wrist's own sweep turns it
// further. The fraction is the plan's: 0.5 gives the plan of sessions recorded before it.
TEST(PoseDesignTest, TheWristTurnsLessInTheOtherSweeps) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  for (const double fraction : {0.25, 0.5}) {
    ProcedureConfig config = Designed();
    config.designed_wrist_fraction = fraction;
    double widest_other = 0, widest_own = 0;
    int others_turned = 0;
    for (const PlannedPose& p : FitPoses(PlanCalibration(nominal, config))) {
      if (p.role != PoseRole::kSweep) continue;
      const double wrist = std::abs(p.pulses[3] - arm::kNeutralPulseUs -
                                    (p.swept == arm::Joint::kShoulder ? config.shoulder_sweep_wrist_us : 0.0));
      if (p.swept == arm::Joint::kWrist) {
        widest_own = std::max(widest_own, wrist);
      } else {
        widest_other = std::max(widest_other, wrist);
        if (wrist > 0) ++others_turned;
      }
    }
    EXPECT_LE(widest_other, fraction * config.wrist_half_span_us + 1e-9) << fraction;
    if (fraction == 0.25) {
      EXPECT_GT(widest_own, 2 * widest_other);
    }
    if (fraction == 0.5) {
      EXPECT_GT(others_turned, 0);
    }
  }
  ProcedureConfig bad = Designed();
  bad.designed_wrist_fraction = 1.5;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::calib
