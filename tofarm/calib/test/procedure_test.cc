#include "tofarm/calib/procedure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "synthetic.h"

namespace tofarm::calib {
namespace {

using arm::Joint;

// Servos that jump to their target with backlash: the output lags the motor by half the
// play on the side of the last motion (as the simulator's servo model does).
class FakeServos final : public control::ServoController {
 public:
  FakeServos(const arm::ArmModel& truth, const std::array<double, arm::kJointCount>& backlash_deg)
      : truth_(truth), backlash_deg_(backlash_deg) {
    for (int j = 0; j < arm::kJointCount; ++j) output_deg_[j] = truth_.servos[j].AngleDeg(1500);
  }
  void Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) override {
    for (const auto& p : pulses) {
      const double motor = truth_.servos[p.channel].AngleDeg(p.pulse_us);
      const double half = 0.5 * backlash_deg_[p.channel];
      double& out = output_deg_[p.channel];
      if (motor > out + half) out = motor - half;
      if (motor < out - half) out = motor + half;
    }
    now_ += move_time_s;
    ++moves_;
    sent_.push_back(pulses);
  }
  void Stop(const std::vector<int>&) override { ++stops_; }
  bool WaitUntilDone(double) override { return true; }
  void Sleep(double s) override { now_ += s; }
  double Now() const override { return now_; }
  arm::JointAngles Angles() const {
    return {common::DegToRad(output_deg_[0]), common::DegToRad(output_deg_[1]),
            common::DegToRad(output_deg_[2]), common::DegToRad(output_deg_[3])};
  }
  int moves() const { return moves_; }
  int stops() const { return stops_; }
  /// Every group move received, in order.
  const std::vector<std::vector<control::ChannelPulse>>& sent() const { return sent_; }

 private:
  arm::ArmModel truth_;
  std::array<double, arm::kJointCount> backlash_deg_;
  std::array<double, arm::kJointCount> output_deg_{};
  double now_ = 0;
  int moves_ = 0;
  int stops_ = 0;
  std::vector<std::vector<control::ChannelPulse>> sent_;
};

class FakeCamera final : public tof::Camera {
 public:
  FakeCamera() : model_(tof::Sr4000Config()) {}
  const tof::CameraModel& model() const override { return model_; }
  tof::Frame Capture() override { return {}; }
  tof::Frame CaptureAveraged(int) override { return {}; }

 private:
  tof::CameraModel model_;
};

// Targets where the fake servos really hold the arm, seen through the true X_CB.
FindTargetsFn TrueTargets(const testing::Truth& truth, const FakeServos& servos, double noise) {
  auto rng = std::make_shared<std::mt19937>(4);
  return [&truth, &servos, noise, rng](const tof::Frame&, const std::optional<std::vector<common::Vector3>>&) {
    std::normal_distribution<double> n(0, noise);
    TargetPositions p = TargetsOf(arm::TransformPoints(truth.X_CB, arm::ForwardKinematics(truth.arm.geometry, servos.Angles())));
    for (auto& t : p) {
      if (t) *t += common::Vector3(n(*rng), n(*rng), n(*rng));
    }
    return p;
  };
}

TEST(ProcedureTest, PlanVisitsBaseThenSweepsFromTheBaseUpThenValidation) {
  const ProcedureConfig config = testing::PaperPlan();
  arm::ArmModel arm = arm::Al5dPreset();
  const auto plan = PlanCalibration(arm, config, 1600);
  ASSERT_EQ(plan.size(), 7u + 3 * 9 + 8);
  EXPECT_EQ(plan.front().role, PoseRole::kBase);
  EXPECT_EQ(plan.front().pulses[0], 1300);
  EXPECT_EQ(plan[7].swept, Joint::kShoulder);
  EXPECT_EQ(plan[7].pulses[0], 1600);  // sweeps at the centre
  EXPECT_EQ(plan[16].swept, Joint::kElbow);
  EXPECT_EQ(plan[25].swept, Joint::kWrist);
  EXPECT_EQ(plan.back().role, PoseRole::kValidation);
  for (std::size_t i = 8; i < 16; ++i) EXPECT_GT(plan[i].pulses[1], plan[i - 1].pulses[1]);
  arm.geometry.tool_target.reset();
  EXPECT_EQ(PlanCalibration(arm, config).size(), 7u + 2 * 9 + 8);  // no wrist sweep
  ProcedureConfig bad;
  bad.base_offsets_us = {0, 100};
  EXPECT_THROW(PlanCalibration(arm, bad), std::invalid_argument);
}

TEST(ProcedureTest, FacingBasePulseTurnsTheDiscsTowardsTheCamera) {
  const arm::ArmModel arm = arm::Al5dPreset();
  for (double yaw_deg : {-30.0, 0.0, 25.0}) {
    const common::RigidTransform X_CB = testing::CameraPose(1.0, yaw_deg, 5);
    const double pulse = FacingBasePulse(X_CB, arm, 450);
    const double theta = common::DegToRad(arm.servos[0].AngleDeg(pulse));
    const common::Vector3 n(-std::sin(theta), std::cos(theta), 0);
    common::Vector3 to_camera = X_CB.inverse().translation();
    to_camera.z() = 0;
    // Within the µs rounding (0.09°).
    EXPECT_LT(common::RadToDeg(std::acos(n.dot(to_camera.normalized()))), 0.05) << yaw_deg;
  }
  EXPECT_EQ(FacingBasePulse(testing::CameraPose(1.0, 80, 0), arm, 450), 1950);
}

TEST(ProcedureTest, ThePlansCentreIsRoundedToItsStepWithinTheLimits) {
  // The probe's facing pulse moves by a few µs with the noise; the plan does not.
  for (double facing : {1445.2, 1446.0, 1447.9, 1454.9}) EXPECT_EQ(RoundPlanCentre(facing, 900, 2100, 10), 1450) << facing;
  EXPECT_EQ(RoundPlanCentre(1455.1, 900, 2100, 10), 1460);
  // Never beyond a limit: the nearest multiple inside them, else the µs nearest.
  EXPECT_EQ(RoundPlanCentre(2098, 900, 2097.5, 10), 2090);
  EXPECT_EQ(RoundPlanCentre(903, 902.5, 2100, 10), 910);
  EXPECT_EQ(RoundPlanCentre(1003.4, 1001, 1008, 10), 1003);
  EXPECT_EQ(RoundPlanCentre(1446.4, 900, 2100, 0), 1446);
  EXPECT_EQ(RoundPlanCentre(1446.6, 900, 2100, 1), 1447);
  ProcedureConfig bad;
  bad.centre_step_us = -1;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  // The step is part of the plan's id, but a plan to the µs (0 or 1, as every session recorded
  // before the rounding) keeps the id it had without the step, so those sessions still replay.
  const arm::ArmModel arm = arm::Al5dPreset();
  ProcedureConfig to_the_us, unrounded;
  to_the_us.centre_step_us = 1;
  unrounded.centre_step_us = 0;
  EXPECT_EQ(PlanId(arm, to_the_us), PlanId(arm, unrounded));
  EXPECT_NE(PlanId(arm, to_the_us), PlanId(arm, ProcedureConfig{}));
}

TEST(ProcedureTest, RunCountsMovesCapturesAndRealHardwareTime) {
  const testing::Truth truth = testing::MakeTruth(41);
  arm::ArmModel nominal = arm::Al5dPreset();
  FakeServos servos(truth.arm, {});
  FakeCamera camera;
  ProcedureConfig config = testing::PaperPlan();
  int calls = 0, last = 0, total = 0;
  const CalibrationRun run = Calibrate(servos, camera, nominal, TrueTargets(truth, servos, 0.0), config, {},
                                       [&](const ProcedureProgress& p) {
                                         ++calls;
                                         last = p.pose;
                                         total = p.total;
                                         EXPECT_EQ(p.targets_found, 4);
                                       });
  const int poses = 5 + 7 + 27 + 8;
  EXPECT_EQ(run.procedure.captures, poses);
  EXPECT_EQ(run.procedure.moves, 2 * poses);  // overshoot, then the point
  EXPECT_EQ(servos.moves(), run.procedure.moves);
  EXPECT_EQ(calls, poses);
  EXPECT_EQ(last, total);
  EXPECT_EQ(total, poses);
  // The timing model, phase by phase: each move as long as its largest travel at 1000 µs/s
  // (at least 0.1 s; the first for the servos' whole range), which is what the controller's
  // clock counts (the servos keep up: 90 °/s), plus the settles; then the frames at 30/s.
  ASSERT_EQ(run.procedure.phases.size(), 6u);
  const char* names[] = {"probe", "base_rotation", "shoulder_sweep", "elbow_sweep", "wrist_sweep", "validation"};
  const int phase_poses[] = {5, 7, 9, 9, 9, 8};
  double move_s = 0, total_s = 0;
  int moves = 0;
  for (int i = 0; i < 6; ++i) {
    const PhaseTiming& p = run.procedure.phases[static_cast<std::size_t>(i)];
    EXPECT_EQ(p.name, names[i]);
    EXPECT_EQ(p.poses, phase_poses[i]);
    // The fake camera's frames are empty: no target's σ to judge by, so the first average of
    // min_frames_per_capture frames is kept, also at the probe (the paper plan's).
    const int frames = config.min_frames_per_capture;
    EXPECT_EQ(p.frames, p.poses * frames);
    EXPECT_NEAR(p.settle_s, p.poses * config.settle_s, 1e-12);
    EXPECT_NEAR(p.capture_s, p.poses * frames / 30.0, 1e-9);
    moves += p.moves;
    move_s += p.move_s;
    total_s += p.total_s();
  }
  EXPECT_EQ(moves, run.procedure.moves);
  double commanded_s = 0;
  for (std::size_t i = 0; i < servos.sent().size(); ++i) {
    double travel = 0;
    for (int j = 0; j < arm::kJointCount; ++j) {
      travel = std::max(travel, i == 0 ? nominal.servos[j].max_us - nominal.servos[j].min_us
                                       : std::abs(servos.sent()[i][j].pulse_us - servos.sent()[i - 1][j].pulse_us));
    }
    commanded_s += std::max(0.1, std::ceil(travel) / 1000.0);
  }
  EXPECT_NEAR(move_s, commanded_s, 1e-9);
  EXPECT_NEAR(run.procedure.real_hardware_s, total_s, 1e-9);
  EXPECT_NEAR(run.procedure.controller_time_s, move_s + poses * config.settle_s, 1e-9);
  EXPECT_LT(run.procedure.real_hardware_s, 172);  // 1 s a move and two moves a pose before
  ASSERT_TRUE(run.estimate.accepted) << run.estimate.refusals[0];
  EXPECT_EQ(run.estimate.calibration.procedure.captures, poses);
  ASSERT_EQ(run.estimate.calibration.procedure.phases_s.size(), 6u);
  EXPECT_EQ(run.estimate.calibration.procedure.phases_s[2].first, "shoulder_sweep");
  EXPECT_NEAR(run.estimate.calibration.procedure.phases_s[2].second, run.procedure.phases[2].total_s(), 1e-12);
  // The camera faces the targets at base 1500 µs ± the truth's offset.
  EXPECT_NEAR(run.procedure.base_centre_us, 1500 - truth.arm.servos[0].offset_deg / 0.09, 120);
}

// ProcedureConfig::arm_shape: once the probe has given a base frame, a target the arm's shape
// hides by the current estimate is left out of every pose (a plate put on the hand in front of
// the tool disc here), and the probe's poses, captured before any estimate, keep it.
TEST(ProcedureTest, ATargetThePredictionHidesIsLeftOut) {
  const testing::Truth truth = testing::MakeTruth(41);
  const arm::ArmModel nominal = arm::Al5dPreset();
  FakeServos servos(truth.arm, {});
  FakeCamera camera;
  ProcedureConfig config;
  config.arm_shape = arm::BoxesShape(nominal.geometry, 0.070, -1);
  arm::ShapePrimitive plate;
  plate.name = "plate";
  plate.link = arm::ShapeLink::kHand;
  // 5 mm in front of the tool disc, 50 mm along the gripper (clear of the wrist disc's shadow).
  plate.centre = common::Vector3(*nominal.geometry.tool_target, nominal.geometry.target_offset + 0.005, 0);
  plate.half = common::Vector3(0.025, 0.001, 0.050);
  config.arm_shape->parts.push_back(plate);
  const ProcedureRun run = RunProcedure(servos, camera, nominal, TrueTargets(truth, servos, 0.0), config);
  const std::size_t probe = config.probe_offsets_us.size();
  ASSERT_GT(run.data.poses.size(), probe);
  for (std::size_t i = 0; i < run.data.poses.size(); ++i) {
    const PoseObservation& pose = run.data.poses[i];
    EXPECT_EQ(pose.p_CT[3].has_value(), i < probe) << "pose " << i + 1;
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(pose.p_CT[static_cast<std::size_t>(k)].has_value()) << "pose " << i + 1;
  }
  ASSERT_EQ(run.predicted_hidden.size(), run.data.poses.size() - probe);
  EXPECT_NE(run.predicted_hidden.front().find("tool 0 % visible (behind plate)"), std::string::npos)
      << run.predicted_hidden.front();
  // Without the plate nothing of this arm hides a disc from this camera: every target kept.
  config.arm_shape->parts.pop_back();
  FakeServos servos2(truth.arm, {});
  const ProcedureRun plain = RunProcedure(servos2, camera, nominal, TrueTargets(truth, servos2, 0.0), config);
  EXPECT_TRUE(plain.predicted_hidden.empty()) << (plain.predicted_hidden.empty() ? "" : plain.predicted_hidden.front());
  for (const PoseObservation& pose : plain.data.poses) EXPECT_TRUE(pose.p_CT[3].has_value());
}

// The designed plan runs as the paper's: its fit poses (fewer), 20 frames at each fit and
// validation pose, 10 at the probe's, and a calibration the estimator accepts.
TEST(ProcedureTest, TheDesignedPlanRunsItsPosesWithItsFrames) {
  const testing::Truth truth = testing::MakeTruth(41);
  arm::ArmModel nominal = arm::Al5dPreset();
  FakeServos servos(truth.arm, {});
  FakeCamera camera;
  ProcedureConfig config;
  config.plan = PlanKind::kDesigned;
  const CalibrationRun run = Calibrate(servos, camera, nominal, TrueTargets(truth, servos, 0.0), config, {});
  const int fit = static_cast<int>(PlanCalibration(nominal, config).size()) - config.validation_poses;
  EXPECT_LE(fit, config.designed_max_fit_poses);
  EXPECT_EQ(run.procedure.captures, 5 + fit + config.validation_poses);
  EXPECT_EQ(run.procedure.frames, 5 * config.probe_frames_per_capture +
                                      (fit + config.validation_poses) * config.designed_frames_per_capture);
  EXPECT_EQ(run.estimate.calibration.procedure.frames_per_capture, config.designed_frames_per_capture);
  ASSERT_TRUE(run.estimate.accepted) << run.estimate.refusals[0];
}

// The paper's Figure 6(b): a 0.07 rad (4°) deviation of the shoulder sweep's first point.
// With 4° of backlash and every point approached straight from the previous pose, the first
// point (reached from above, the others from below) is off by the full play and the line fit
// rejects it; with overshoot-and-return every point is reached from below and none is.
TEST(ProcedureTest, OvershootRemovesTheFirstPointBacklashDeviation) {
  const testing::Truth truth = testing::MakeTruth(42);
  const arm::ArmModel nominal = arm::Al5dPreset();
  for (double overshoot : {0.0, 40.0}) {
    FakeServos servos(truth.arm, {0, 4.0, 0, 0, 0});
    FakeCamera camera;
    ProcedureConfig config;
    config.overshoot_us = overshoot;
    const CalibrationRun run = Calibrate(servos, camera, nominal, TrueTargets(truth, servos, 0.1e-3), config, {});
    const ServoCalibration& shoulder = run.estimate.calibration.servos[1];
    if (overshoot == 0) {
      ASSERT_EQ(shoulder.rejected.size(), 1u);
      EXPECT_EQ(shoulder.rejected[0].pulse_us, 1500 - config.shoulder_half_span_us);
      EXPECT_NEAR(std::abs(shoulder.rejected[0].residual_deg), 4.0, 0.5);
    } else {
      EXPECT_TRUE(shoulder.rejected.empty());
      EXPECT_TRUE(run.estimate.accepted) << run.estimate.refusals[0];
      EXPECT_GT(shoulder.r2, 0.99999);
    }
  }
}

// Issue #10: with the shoulder's min_us at 1100 the shoulder sweep's first point (1110 µs) is
// inside the limit, but its approach from 40 µs below (1070 µs) is not. The plan is refused
// whole before anything moves (the overshoot is not adapted or clamped).
TEST(ProcedureTest, AnOvershootBelowALimitIsRefusedBeforeTheFirstMove) {
  const testing::Truth truth = testing::MakeTruth(41);
  arm::ArmModel nominal = arm::Al5dPreset();
  nominal.servo(Joint::kShoulder).min_us = 1100;
  FakeServos servos(truth.arm, {});
  FakeCamera camera;
  const ProcedureConfig config;
  try {
    RunProcedure(servos, camera, nominal, TrueTargets(truth, servos, 0.0), config);
    FAIL() << "the plan was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("shoulder pulse 1070.0 µs is outside the servo's limits [1100, 2500] µs"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("approach"), std::string::npos) << what;
  }
  EXPECT_EQ(servos.moves(), 0);
  EXPECT_THROW(PlanCalibration(nominal, config), std::invalid_argument);
  // Without the overshoot the same limits are fine.
  ProcedureConfig straight;
  straight.overshoot_us = 0;
  EXPECT_NO_THROW(PlanCalibration(nominal, straight));
}

// Every command of a whole calibration reaches the controller through the joint commander:
// each is a group move of all five joints on the nominal arm's channels, every pulse inside
// its servo's limits and every joint angle inside the joint's limits, and the controller
// received exactly the moves the commander counted.
TEST(ProcedureTest, EveryCommandOfACalibrationPassesTheCommandersLimits) {
  const testing::Truth truth = testing::MakeTruth(43);
  arm::ArmModel nominal = arm::Al5dPreset();
  // Tight limits, just wide enough for the default plan and its approaches.
  nominal.servo(Joint::kShoulder).min_us = 1060;
  nominal.servo(Joint::kShoulder).max_us = 1900;
  nominal.servo(Joint::kElbow).min_us = 1010;
  nominal.servo(Joint::kWrist).max_us = 2290;
  FakeServos servos(truth.arm, {0, 0.3, 0.3, 0.3, 0});
  FakeCamera camera;
  const ProcedureConfig config;
  const ProcedureRun run = RunProcedure(servos, camera, nominal, TrueTargets(truth, servos, 0.05e-3), config);
  ASSERT_GT(run.moves, 0);
  EXPECT_EQ(servos.moves(), run.moves);
  ASSERT_EQ(static_cast<int>(servos.sent().size()), run.moves);
  for (const auto& move : servos.sent()) {
    ASSERT_EQ(move.size(), static_cast<std::size_t>(arm::kJointCount));
    for (int j = 0; j < arm::kJointCount; ++j) {
      const arm::ServoMap& s = nominal.servos[j];
      EXPECT_EQ(move[j].channel, s.channel);
      EXPECT_GE(move[j].pulse_us, s.min_us);
      EXPECT_LE(move[j].pulse_us, s.max_us);
      const double deg = s.AngleDeg(move[j].pulse_us);
      EXPECT_GE(deg, s.min_angle_deg);
      EXPECT_LE(deg, s.max_angle_deg);
    }
  }
  EXPECT_EQ(servos.stops(), 0);
}

}  // namespace
}  // namespace tofarm::calib
