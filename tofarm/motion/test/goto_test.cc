#include "tofarm/motion/goto.h"
#include "tofarm/motion/pick.h"

#include <gtest/gtest.h>

#include <random>

#include "tofarm/calib/evaluation.h"
#include "tofarm/common/units.h"
#include "tofarm/studies/goto_study.h"
#include "tofarm/studies/simulated_calibration.h"

namespace tofarm::motion {
namespace {

using common::Vector3;

// One calibration of the default scene (4 µs deadband, 0.3° backlash) for every test.
class GotoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::Simulation s(sim::DefaultScene());
    const calib::CalibrationRun run = studies::CalibrateInSimulation(s, arm::Al5dPreset());
    ASSERT_TRUE(run.estimate.accepted);
    const calib::Calibration& c = run.estimate.calibration;
    cal_ = new CalibratedArm{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
  }
  static void TearDownTestSuite() { delete cal_; }
  static CalibratedArm* cal_;
};
CalibratedArm* GotoTest::cal_ = nullptr;

std::vector<std::pair<Vector3, double>> Targets(const CalibratedArm& cal, int n, std::uint32_t seed) {
  std::vector<std::pair<Vector3, double>> out;
  for (const studies::GotoTarget& t : studies::RandomGotoTargets(cal, n, seed)) out.push_back({t.p_CE, t.pitch});
  return out;
}

TEST_F(GotoTest, ClosedLoopLandsWithinAMillimetreAndNoWorseThanOpenLoop) {
  sim::Simulation s(sim::DefaultScene());
  control::JointCommander commander(s.controller(), cal_->arm);
  GotoConfig closed;
  GotoConfig open;
  open.correction_rounds = 0;
  double worst_closed = 0, sum_open = 0, sum_closed = 0;
  const auto targets = Targets(*cal_, 6, 5);
  for (const auto& [p_CE, pitch] : targets) {
    const GotoResult r = Goto(commander, &s.camera(), *cal_, p_CE, pitch, closed);
    ASSERT_TRUE(r.reachable) << r.reason;
    ASSERT_FALSE(r.iterations.empty());
    EXPECT_TRUE(r.iterations.front().measured_tcp_C.has_value()) << r.iterations.front().note;
    const double e_closed = (*s.Truth().tcp_C - p_CE).norm();
    const GotoResult o = Goto(commander, &s.camera(), *cal_, p_CE, pitch, open);
    ASSERT_EQ(o.iterations.size(), 1u);
    EXPECT_EQ(o.moves, 2);  // one approach: from below, then to the pose
    const double e_open = (*s.Truth().tcp_C - p_CE).norm();
    worst_closed = std::max(worst_closed, e_closed);
    sum_closed += e_closed * e_closed;
    sum_open += e_open * e_open;
  }
  EXPECT_LT(worst_closed, 1.5e-3);
  EXPECT_LT(std::sqrt(sum_closed / targets.size()), 1.0e-3);
  // A correction is applied only when it exceeds what the measurement alone could explain,
  // so closing the loop never lands worse than the open-loop approach here.
  EXPECT_LE(sum_closed, sum_open * (1 + 1e-9));
}

// GotoConfig::arm_shape: a tool disc the calibration predicts hidden (a plate put on the hand
// 5 mm in front of it) is not used, whatever its pixels: one move, no correction, the reason in
// the note; with the arm's shape alone the same goto measures the tool disc.
TEST_F(GotoTest, AToolDiscPredictedHiddenIsNotUsed) {
  sim::Simulation s(sim::DefaultScene());
  control::JointCommander commander(s.controller(), cal_->arm);
  GotoConfig config;
  config.arm_shape = arm::BoxesShape(cal_->arm.geometry, 0.070, -1);
  const auto targets = Targets(*cal_, 1, 5);
  const GotoResult plain = Goto(commander, &s.camera(), *cal_, targets[0].first, targets[0].second, config);
  ASSERT_TRUE(plain.reachable) << plain.reason;
  EXPECT_TRUE(plain.iterations.front().measured_tcp_C.has_value()) << plain.iterations.front().note;
  arm::ShapePrimitive plate;
  plate.name = "plate";
  plate.link = arm::ShapeLink::kHand;
  plate.centre = Vector3(*cal_->arm.geometry.tool_target, cal_->arm.geometry.target_offset + 0.005, 0);
  plate.half = Vector3(0.025, 0.001, 0.050);
  config.arm_shape->parts.push_back(plate);
  const GotoResult hidden = Goto(commander, &s.camera(), *cal_, targets[0].first, targets[0].second, config);
  ASSERT_TRUE(hidden.reachable) << hidden.reason;
  ASSERT_EQ(hidden.iterations.size(), 1u);
  EXPECT_FALSE(hidden.iterations.front().measured_tcp_C.has_value());
  EXPECT_NE(hidden.iterations.front().note.find("the arm's model predicts 0 %"), std::string::npos)
      << hidden.iterations.front().note;
}

TEST_F(GotoTest, AnUnreachableOrUnsafeTargetMovesNothing) {
  sim::Simulation s(sim::DefaultScene());
  control::JointCommander commander(s.controller(), cal_->arm);
  // 1 m beyond the base point: out of reach.
  const Vector3 far_C = cal_->X_CB * Vector3(1.0, 0, 0.1);
  GotoResult r = Goto(commander, &s.camera(), *cal_, far_C, std::nullopt, {});
  EXPECT_FALSE(r.reachable);
  EXPECT_NE(r.reason.find("no gripper pitch"), std::string::npos) << r.reason;
  // Below the table (z_B = −100 mm), in reach.
  r = Goto(commander, &s.camera(), *cal_, cal_->X_CB * Vector3(0.2, 0, -0.10), common::DegToRad(-60), {});
  EXPECT_FALSE(r.reachable);
  EXPECT_NE(r.reason.find("below the table"), std::string::npos) << r.reason;
  r = Goto(commander, &s.camera(), *cal_, Vector3(NAN, 0, 1), std::nullopt, {});
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(commander.moves(), 0);
}

TEST_F(GotoTest, WithoutACameraItMovesOnceAndSaysSo) {
  sim::Simulation s(sim::DefaultScene());
  control::JointCommander commander(s.controller(), cal_->arm);
  const auto targets = Targets(*cal_, 1, 9);
  const GotoResult r = Goto(commander, nullptr, *cal_, targets[0].first, targets[0].second, {});
  ASSERT_TRUE(r.reachable) << r.reason;
  EXPECT_EQ(r.iterations.size(), 1u);
  EXPECT_EQ(r.captures, 0);
  EXPECT_NE(r.note.find("no camera"), std::string::npos);
  EXPECT_NEAR(r.real_hardware_s, 2.0, 1e-12);
}

TEST(TrustedToolDiscTest, APartlyHiddenDiscIsNotTrusted) {
  const tof::CameraModel camera(tof::Sr4000Config());
  const Vector3 p_C(0, 0, 0.9), normal_C(0, 0, -1);
  targets::TargetObservation o;
  o.has_position = true;
  o.p_C = p_C;
  // A 28 mm disc facing the camera at 0.9 m covers about 68 px on the SR4000.
  o.pixels = 66;
  GotoConfig config;
  std::string why;
  EXPECT_TRUE(TrustedToolDisc(o, p_C, normal_C, 0.028, camera, config, &why)) << why;
  o.pixels = 9;
  EXPECT_FALSE(TrustedToolDisc(o, p_C, normal_C, 0.028, camera, config, &why));
  EXPECT_NE(why.find("partly hidden"), std::string::npos) << why;
  o.pixels = 66;
  o.p_C = p_C + Vector3(0.03, 0, 0);
  EXPECT_FALSE(TrustedToolDisc(o, p_C, normal_C, 0.028, camera, config, &why));
  o.p_C = p_C;
  o.nan_pixels = 30;
  EXPECT_FALSE(TrustedToolDisc(o, p_C, normal_C, 0.028, camera, config, &why));
}

// The SSC-32 executes whole µs: of the whole µs either side of each joint's exact pulse,
// SolvePose sends the combination whose tool centre point lies nearest the target, which
// leaves less error than rounding each joint alone, and never more (on these 200 targets
// 0.157 mm RMS against 0.237 mm, 2026-12-25).
TEST(SolvePoseTest, WholePulsesPutTheToolCentrePointNearerThanRounding) {
  const arm::ArmModel arm = arm::Al5dPreset();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> offset(-250, 250), fraction(-0.5, 0.5);
  double sum_rounded = 0, sum_chosen = 0;
  int n = 0;
  while (n < 200) {
    arm::PulseWidths exact{};
    for (int j = 0; j < arm::kKinematicJointCount; ++j) exact[j] = 1500 + std::round(offset(rng)) + fraction(rng);
    exact[static_cast<int>(arm::Joint::kGripper)] = 1500;
    const arm::JointAngles q = arm::AnglesFromPulses(arm, exact);
    const Vector3 p_BE = arm::ForwardKinematics(arm.geometry, q).tcp;
    double pitch_used = 0;
    std::string why;
    const auto chosen = SolvePose(arm, 0, p_BE, arm::IkPitch(arm.geometry, q), 1500, 0, &pitch_used, &why);
    if (!chosen) continue;  // outside a limit or refused: not this test's concern
    arm::PulseWidths rounded = exact;
    for (double& us : rounded) us = std::round(us);
    const arm::JointAngles qc = arm::AnglesFromPulses(arm, *chosen);
    // The same IK solution: each joint within a µs of the exact pulse.
    bool same_solution = true;
    for (int j = 0; j < arm::kKinematicJointCount; ++j) {
      EXPECT_EQ((*chosen)[j], std::round((*chosen)[j]));
      same_solution = same_solution && std::abs((*chosen)[j] - exact[j]) < 1.0;
    }
    if (!same_solution) continue;  // IK preferred another branch for this target
    const double e_chosen = (arm::ForwardKinematics(arm.geometry, qc).tcp - p_BE).norm();
    const double e_rounded = (arm::ForwardKinematics(arm.geometry, arm::AnglesFromPulses(arm, rounded)).tcp - p_BE).norm();
    EXPECT_LE(e_chosen, e_rounded + 1e-12);
    EXPECT_LT(std::abs(arm::IkPitch(arm.geometry, qc) - arm::IkPitch(arm.geometry, q)), common::DegToRad(0.5));
    sum_rounded += e_rounded * e_rounded;
    sum_chosen += e_chosen * e_chosen;
    ++n;
  }
  const double rms_rounded = std::sqrt(sum_rounded / n), rms_chosen = std::sqrt(sum_chosen / n);
  EXPECT_GT(rms_rounded, 0.05e-3);  // rounding alone leaves a tenth of a millimetre or more
  EXPECT_LT(rms_chosen, 0.75 * rms_rounded) << "rounded " << rms_rounded * 1e3 << " mm, chosen " << rms_chosen * 1e3;
}

// Issue #19: the pick acts on the object location corrected by the calibration's range-error
// model, along each point's ray; without a model the location is as measured.
TEST(PickCorrectRangesTest, MovesTheObjectAlongItsRaysByTheModel) {
  PickObject measured;
  measured.axis_C = common::Vector3(0.05, 0.10, 0.85);
  measured.surface_C = common::Vector3(0.05, 0.10, 0.84);
  measured.width = 0.02;
  measured.height = 0.04;
  EXPECT_EQ(CorrectRanges(measured, {}).axis_C, measured.axis_C);
  tof::RangeCorrection model;
  model.model = tof::RangeModel::kCyclic;
  model.offset = 0.004;
  model.cyclic_sin = 0.003;
  const PickObject corrected = CorrectRanges(measured, model);
  for (const auto& [m, c] : {std::pair{measured.axis_C, corrected.axis_C}, std::pair{measured.surface_C, corrected.surface_C}}) {
    EXPECT_NEAR(c.norm(), m.norm() - model.Error(m.norm()), 1e-12);
    EXPECT_NEAR(c.normalized().dot(m.normalized()), 1.0, 1e-12);
  }
  EXPECT_EQ(corrected.width, measured.width);
  EXPECT_EQ(corrected.up_C, measured.up_C);
}

}  // namespace
}  // namespace tofarm::motion
