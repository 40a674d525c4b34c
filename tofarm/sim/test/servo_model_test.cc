#include "tofarm/sim/servo_model.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include "tofarm/common/units.h"

namespace tofarm::sim {
namespace {

arm::ServoMap Map() {
  arm::ServoMap m;
  m.gain_deg_per_us = 0.09;
  m.offset_deg = 10;
  m.min_us = 700;
  m.max_us = 2300;
  m.min_angle_deg = -180;
  m.max_angle_deg = 180;
  return m;
}

ServoDynamics Dynamics(double deadband_us, double backlash_deg, double speed = 100) {
  ServoDynamics d;
  d.deadband_us = deadband_us;
  d.backlash_deg = backlash_deg;
  d.speed_deg_per_s = speed;
  return d;
}

TEST(ServoModelTest, TruthMapAndClamp) {
  const ServoModel s(Map(), Dynamics(0, 0), 1500);
  EXPECT_DOUBLE_EQ(s.TargetAngleDeg(1500), 10);
  EXPECT_DOUBLE_EQ(s.TargetAngleDeg(1600), 10 + 9);
  EXPECT_DOUBLE_EQ(s.TargetAngleDeg(2500), 10 + 0.09 * 800);  // clamped to max_us
  EXPECT_DOUBLE_EQ(s.TargetAngleDeg(100), 10 - 0.09 * 800);   // clamped to min_us
  arm::ServoMap limited = Map();
  limited.max_angle_deg = 30;
  EXPECT_DOUBLE_EQ(ServoModel(limited, Dynamics(0, 0), 1500).TargetAngleDeg(2000), 30);
  ServoModel c(Map(), Dynamics(0, 0), 1500);
  c.Command(2600, 0, 0);
  EXPECT_DOUBLE_EQ(c.commanded_pulse_us(), 2300);
}

TEST(ServoModelTest, DeadbandKeepsTheServoStill) {
  ServoModel s(Map(), Dynamics(10, 0), 1500);  // ±5 µs = ±0.45°
  s.Command(1504, 0, 0);
  EXPECT_DOUBLE_EQ(s.MotorAngleDeg(10), 10);
  s.Command(1496, 0, 0);
  EXPECT_DOUBLE_EQ(s.MotorAngleDeg(10), 10);
  s.Command(1506, 0, 0);
  EXPECT_NEAR(s.MotorAngleDeg(10), 10 + 0.54, 1e-12);
  // A small step back from there stays within the band around where it now stands.
  s.Command(1502, 0, 10);
  EXPECT_NEAR(s.MotorAngleDeg(20), 10 + 0.54, 1e-12);
}

TEST(ServoModelTest, BacklashLagsOnTheSideOfTheLastMotion) {
  ServoModel s(Map(), Dynamics(0, 2.0), 1500);
  EXPECT_DOUBLE_EQ(s.OutputAngleDeg(0), 10);
  s.Command(1600, 0, 0);  // up to 19°
  EXPECT_NEAR(s.OutputAngleDeg(100), 19 - 1, 1e-12);
  s.Command(1500, 0, 100);  // down to 10°
  EXPECT_NEAR(s.OutputAngleDeg(200), 10 + 1, 1e-12);
  // Reversing by less than the play leaves the output where it was.
  s.Command(1510, 0, 200);  // motor 10.9°: output stays at 11
  EXPECT_NEAR(s.OutputAngleDeg(300), 11, 1e-12);
}

TEST(ServoModelTest, BacklashOutputAlwaysWithinHalfThePlay) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pulse(800, 2200);
  ServoModel s(Map(), Dynamics(4, 1.0, 200), 1500);
  double t = 0;
  double last_target = s.TargetAngleDeg(1500);
  for (int k = 0; k < 200; ++k) {
    const double p = pulse(rng);
    const double before = s.MotorAngleDeg(t);
    s.Command(p, 0.1, t);
    const double target = s.TargetAngleDeg(p);
    for (int i = 0; i < 5; ++i) {
      t += 0.05;
      const double m = s.MotorAngleDeg(t), o = s.OutputAngleDeg(t);
      EXPECT_LE(std::abs(o - m), 0.5 + 1e-12);
    }
    t = std::max(t, s.arrival_s());
    // A move longer than the whole play takes the output to the lagging side.
    const bool moved = std::abs(target - before) > 1.0;
    if (moved) {
      const double dir = target > before ? 1 : -1;
      EXPECT_NEAR(s.OutputAngleDeg(t), target - dir * 0.5, 1e-9);
      last_target = target;
    }
  }
  EXPECT_NE(last_target, 0);
}

TEST(ServoModelTest, MoveTimeIsTheLongerOfSpeedAndCommand) {
  ServoModel s(Map(), Dynamics(0, 0, 90), 1500);
  s.Command(2500, 0, 1.0);  // 72° at 90°/s: 0.8 s
  EXPECT_NEAR(s.arrival_s(), 1.8, 1e-12);
  EXPECT_NEAR(s.MotorAngleDeg(1.4), 10 + 36, 1e-9);  // linear: halfway at half time
  EXPECT_TRUE(s.MovingAt(1.7));
  EXPECT_FALSE(s.MovingAt(1.8));
  s.Command(1500, 3.0, 2.0);  // slower than the speed allows: the commanded 3 s
  EXPECT_NEAR(s.arrival_s(), 5.0, 1e-12);
  // A new command mid-motion starts from where the motor is.
  s.Command(2000, 0, 3.5);
  EXPECT_NEAR(s.MotorAngleDeg(3.5), 82 - 36, 1e-9);
}

SceneArm TestArm() {
  SceneArm a;
  for (auto& d : a.dynamics) d = Dynamics(0, 0, 100);
  a.model.servo(arm::Joint::kElbow).channel = 7;  // wired elsewhere
  return a;
}

TEST(SimServoControllerTest, ChannelsClockAndWait) {
  SimClock clock;
  SimServoController c(TestArm(), clock);
  EXPECT_EQ(c.Now(), 0);
  EXPECT_NEAR(c.JointAnglesNow().shoulder, common::DegToRad(90), 1e-12);
  c.Move({{1, 1600}, {7, 1400}, {2, 2400}}, 0.5);  // channel 2 drives nothing now
  EXPECT_TRUE(c.Moving());
  EXPECT_FALSE(c.WaitUntilDone(0.2));
  EXPECT_NEAR(c.Now(), 0.2, 1e-12);
  EXPECT_TRUE(c.WaitUntilDone(10));
  EXPECT_NEAR(c.Now(), 0.5, 1e-12);  // 9° at 100°/s is quicker than the commanded 0.5 s
  EXPECT_FALSE(c.Moving());
  const arm::JointAngles q = c.JointAnglesNow();
  EXPECT_NEAR(q.shoulder, common::DegToRad(99), 1e-12);
  EXPECT_NEAR(q.elbow, common::DegToRad(-99), 1e-12);
  EXPECT_NEAR(q.base, 0, 1e-12);
  c.Sleep(1.25);
  EXPECT_NEAR(c.Now(), 1.75, 1e-12);
  EXPECT_THROW(c.Move({{32, 1500}}, 0), std::invalid_argument);
  EXPECT_THROW(c.Move({{1, 1500}}, -1), std::invalid_argument);
  EXPECT_THROW(c.Move({{1, std::nan("")}}, 0), std::invalid_argument);
}

TEST(SimServoControllerTest, StiffUnlessACompliance) {
  SceneArm a = TestArm();
  a.initial_pulses_us = {1500, 1000, 1500, 1500, 1500};  // shoulder 45°, reaching forward
  SimClock clock;
  const arm::JointAngles stiff = SimServoController(a, clock).JointAnglesNow();
  EXPECT_NEAR(stiff.shoulder, common::DegToRad(45), 1e-12);
  a.dynamics[1].compliance_deg_per_n_m = 2.0;
  a.dynamics[3].compliance_deg_per_n_m = 2.0;
  const arm::JointAngles soft = SimServoController(a, clock).JointAnglesNow();
  EXPECT_LT(soft.shoulder, stiff.shoulder - common::DegToRad(0.1));  // droops
  EXPECT_DOUBLE_EQ(soft.elbow, stiff.elbow);                         // stiff elbow
  EXPECT_LT(soft.wrist, stiff.wrist);
  // The droop is the compliance times the gravity torque: twice the compliance, twice it.
  const auto d1 = GravityDroop(a.model.geometry, stiff, {1.0, std::nullopt, std::nullopt});
  const auto d2 = GravityDroop(a.model.geometry, stiff, {2.0, std::nullopt, std::nullopt});
  EXPECT_NEAR(d2[0], 2 * d1[0], 1e-15);
  EXPECT_GT(d1[0], 0);
}

}  // namespace
}  // namespace tofarm::sim
