#include "tofarm/control/joint_commander.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace tofarm::control {
namespace {

using arm::Joint;

// Records every command it receives.
class RecordingController final : public ServoController {
 public:
  void Move(const std::vector<ChannelPulse>& pulses, double move_time_s) override {
    moves.push_back(pulses);
    times.push_back(move_time_s);
    now_ += move_time_s;
  }
  void Stop(const std::vector<int>& channels) override { stops.push_back(channels); }
  bool WaitUntilDone(double) override { return finishes; }
  void Sleep(double s) override { now_ += s; }
  double Now() const override { return now_; }

  std::vector<std::vector<ChannelPulse>> moves;
  std::vector<double> times;
  std::vector<std::vector<int>> stops;
  bool finishes = true;

 private:
  double now_ = 0;
};

arm::ArmModel Arm() {
  arm::ArmModel arm = arm::Al5dPreset();
  // Channels as a user might wire them, not 0-4.
  const int channels[] = {16, 17, 18, 19, 20};
  for (int j = 0; j < arm::kJointCount; ++j) arm.servos[j].channel = channels[j];
  arm.servo(Joint::kShoulder).min_us = 1100;
  return arm;
}

CommanderConfig Straight() {
  CommanderConfig config;
  config.calibrated_side = false;
  return config;
}

TEST(JointCommanderTest, SendsAllJointsOnTheirChannelsWithTheMoveTime) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  JointCommander commander(c, arm, Straight());
  arm::PulseWidths p = arm::NeutralPulses();
  p[1] = 1400;
  commander.MoveTo(p, 2.5);
  ASSERT_EQ(c.moves.size(), 1u);
  ASSERT_EQ(c.moves[0].size(), 5u);
  for (int j = 0; j < arm::kJointCount; ++j) {
    EXPECT_EQ(c.moves[0][j].channel, 16 + j);
    EXPECT_EQ(c.moves[0][j].pulse_us, p[j]);
  }
  EXPECT_EQ(c.times[0], 2.5);
  commander.MoveTo(p);
  EXPECT_EQ(c.times[1], commander.config().move_time_s);
  EXPECT_EQ(commander.moves(), 2);
  EXPECT_EQ(*commander.last_sent(), p);
}

TEST(JointCommanderTest, RefusesAPulseOutsideTheServosLimitsAndSendsNothing) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  JointCommander commander(c, arm);
  arm::PulseWidths p = arm::NeutralPulses();
  p[1] = 1070;
  const auto refusal = commander.Check(p);
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->kind, Refusal::Kind::kPulse);
  EXPECT_EQ(refusal->joint, Joint::kShoulder);
  EXPECT_EQ(refusal->message(), "shoulder pulse 1070.0 µs is outside the servo's limits [1100, 2500] µs");
  EXPECT_THROW(commander.MoveTo(p), RefusedMove);
  EXPECT_TRUE(c.moves.empty());
  // The board's own range holds for every joint too: nothing is clamped into it.
  p = arm::NeutralPulses();
  p[4] = 2600;
  EXPECT_EQ(commander.Check(p)->joint, Joint::kGripper);
  p[4] = std::nan("");
  EXPECT_EQ(commander.Check(p)->kind, Refusal::Kind::kNotFinite);
  EXPECT_TRUE(c.moves.empty());
}

TEST(JointCommanderTest, RefusesAJointAngleOutsideTheJointsLimits) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  JointCommander commander(c, arm);
  arm::PulseWidths p = arm::NeutralPulses();
  p[2] = 600;  // elbow −171°: inside the pulse limits, beyond the elbow's −165°
  const auto refusal = commander.Check(p);
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->kind, Refusal::Kind::kAngle);
  EXPECT_EQ(refusal->joint, Joint::kElbow);
  EXPECT_NEAR(refusal->value, -171.0, 1e-9);
  EXPECT_NE(refusal->message().find("elbow angle -171.0° is outside the joint's limits [-165, 0]°"),
            std::string::npos)
      << refusal->message();
}

TEST(JointCommanderTest, RefusesAToolBelowTheTableOrBehindTheBase) {
  RecordingController c;
  arm::ArmModel arm = Arm();
  JointCommander commander(c, arm);
  // Shoulder 35° forward of vertical (55°), elbow folded to −140°, wrist pointing down: the
  // tool centre point ends below z_B = −70 mm.
  arm::PulseWidths p = arm::NeutralPulses();
  p[1] = 1500 + (55.0 - 90.0) / 0.09;
  p[2] = 1500 + (-140.0 + 90.0) / 0.09;
  p[3] = 1500 + (-60.0) / 0.09;
  const arm::ArmPoints pts = arm::ForwardKinematics(arm.geometry, arm::AnglesFromPulses(arm, p));
  ASSERT_LT(pts.tcp.z(), -0.070);
  auto refusal = commander.Check(p);
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->kind, Refusal::Kind::kBelowTable);
  EXPECT_EQ(refusal->point, "tool centre point");
  EXPECT_NE(refusal->message().find("below the table plane at z_B = -70 mm"), std::string::npos)
      << refusal->message();
  // Without a table in the workspace the same pose passes.
  arm.workspace.table_below_base.reset();
  EXPECT_FALSE(commander.Check(p).has_value());

  // Leaning back: the shoulder at 170° puts the wrist far behind the base axis.
  arm.workspace = arm::Workspace{};
  p = arm::NeutralPulses();
  p[1] = 1500 + (170.0 - 90.0) / 0.09;
  p[2] = 1500 + (-10.0 + 90.0) / 0.09;
  refusal = commander.Check(p);
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->kind, Refusal::Kind::kBehindBase);
  EXPECT_TRUE(c.moves.empty());
}

TEST(JointCommanderTest, AnApproachChecksBothPosesBeforeTheFirstMove) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  JointCommander commander(c, arm);  // approach from 40 µs below
  arm::PulseWidths p = arm::NeutralPulses();
  p[1] = 1110;  // inside the limit; its approach at 1070 µs is not
  EXPECT_FALSE(commander.Check(p).has_value());
  const auto refusal = commander.CheckApproach(p);
  ASSERT_TRUE(refusal.has_value());
  EXPECT_TRUE(refusal->approach);
  EXPECT_EQ(refusal->message(),
            "the approach from 40 µs below the pose: shoulder pulse 1070.0 µs is outside the "
            "servo's limits [1100, 2500] µs");
  EXPECT_THROW(commander.Approach(p), RefusedMove);
  EXPECT_TRUE(c.moves.empty());

  p[1] = 1300;
  commander.Approach(p);
  ASSERT_EQ(c.moves.size(), 2u);
  for (int j = 0; j < arm::kJointCount; ++j) {
    const double below = j < arm::kKinematicJointCount ? p[j] - 40 : p[j];
    EXPECT_EQ(c.moves[0][j].pulse_us, below) << j;
    EXPECT_EQ(c.moves[1][j].pulse_us, p[j]) << j;
  }
}

// Every move keeps each positioning joint on the calibrated side: a joint that would arrive
// from above (or whose side is not known) goes 40 µs below first, the others straight.
TEST(JointCommanderTest, MovesReachEveryJointFromBelow) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  JointCommander commander(c, arm);
  arm::PulseWidths p = arm::NeutralPulses();
  commander.MoveTo(p);  // the first move: no side known, every joint from below
  ASSERT_EQ(c.moves.size(), 2u);
  for (int j = 0; j < arm::kJointCount; ++j) {
    EXPECT_EQ(c.moves[0][j].pulse_us, j < arm::kKinematicJointCount ? p[j] - 40 : p[j]) << j;
  }
  arm::PulseWidths q = p;
  q[0] += 100;  // up: straight
  q[1] -= 100;  // down: overshoot and return
  q[4] -= 300;  // the gripper is not a positioning joint
  commander.MoveTo(q);
  ASSERT_EQ(c.moves.size(), 4u);
  EXPECT_EQ(c.moves[2][0].pulse_us, q[0]);
  EXPECT_EQ(c.moves[2][1].pulse_us, q[1] - 40);
  EXPECT_EQ(c.moves[2][2].pulse_us, q[2]);  // held, its last motion upward
  EXPECT_EQ(c.moves[2][4].pulse_us, q[4]);
  for (int j = 0; j < arm::kJointCount; ++j) EXPECT_EQ(c.moves[3][j].pulse_us, q[j]) << j;
  arm::PulseWidths r = q;
  r[2] += 50;
  commander.MoveTo(r);  // every joint arrives from below or holds after an upward motion
  ASSERT_EQ(c.moves.size(), 5u);
  EXPECT_FALSE(commander.SidePose(r).has_value());
  // An overshoot a limit forbids refuses the move, and nothing is sent.
  arm::PulseWidths low = r;
  low[1] = 1110;  // inside [1100, 2500]; its overshoot at 1070 µs is not
  EXPECT_THROW(commander.MoveTo(low), RefusedMove);
  EXPECT_EQ(c.moves.size(), 5u);
  // Switched off, the same move goes straight.
  JointCommander straight(c, arm, Straight());
  straight.MoveTo(low);
  EXPECT_EQ(c.moves.size(), 6u);
}

// With a speed, a move lasts as long as its largest travel takes (whole ms, at least
// move_time_s; the first for the servos' whole range), and the modelled real duration is
// that or, when longer, the largest rotation at the servos' top speed.
TEST(JointCommanderTest, MovesAreTimedByTheirSizeAndModelled) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  CommanderConfig config = Straight();
  config.move_time_s = 0.2;
  config.speed_us_per_s = 1000;
  JointCommander commander(c, arm, config);
  arm::PulseWidths p = arm::NeutralPulses();
  commander.MoveTo(p);
  EXPECT_DOUBLE_EQ(c.times[0], 2.0);  // 500–2500 µs at 1000 µs/s
  p[2] += 450.5;
  commander.MoveTo(p);
  EXPECT_DOUBLE_EQ(c.times[1], 0.451);
  p[2] -= 50;
  commander.MoveTo(p);
  EXPECT_DOUBLE_EQ(c.times[2], 0.2);
  EXPECT_DOUBLE_EQ(commander.modelled_move_s(), 2.0 + 0.451 + 0.2);
  // A servo slower than the commanded time: 450 µs at 0.09 °/µs is 40.5° at 50 °/s.
  arm::PulseWidths q = arm::NeutralPulses();
  q[0] += 450;
  EXPECT_NEAR(MoveDuration(arm, arm::NeutralPulses(), q, 0.2, 50),
              std::abs(arm.servos[0].gain_deg_per_us) * 450 / 50, 1e-12);
  EXPECT_DOUBLE_EQ(MoveDuration(arm, std::nullopt, q, 0.7, 50), 0.7);
}

TEST(JointCommanderTest, StopsTheArmWhenAMoveDoesNotFinish) {
  RecordingController c;
  c.finishes = false;
  const arm::ArmModel arm = Arm();
  JointCommander commander(c, arm);
  EXPECT_THROW(commander.MoveTo(arm::NeutralPulses()), std::runtime_error);
  ASSERT_EQ(c.stops.size(), 1u);
  EXPECT_EQ(c.stops[0], (std::vector<int>{16, 17, 18, 19, 20}));
  commander.Stop();
  EXPECT_EQ(c.stops.size(), 2u);
}

TEST(JointCommanderTest, ConfigIsValidated) {
  RecordingController c;
  const arm::ArmModel arm = Arm();
  CommanderConfig bad;
  bad.approach_us = -1;
  EXPECT_THROW(JointCommander(c, arm, bad), std::invalid_argument);
  bad = {};
  bad.move_timeout_s = 0;
  EXPECT_THROW(JointCommander(c, arm, bad), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::control
