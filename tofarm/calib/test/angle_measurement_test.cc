#include "tofarm/calib/angle_measurement.h"

#include <gtest/gtest.h>

#include <random>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"

namespace tofarm::calib {
namespace {

TEST(AngleMeasurementTest, RecoversForwardKinematicsAnglesExactly) {
  const arm::ArmModel arm = arm::Al5dPreset();
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 500; ++trial) {
    arm::JointAngles q;
    q.base = 1.4 * u(rng);
    q.shoulder = common::DegToRad(90 + 70 * u(rng));
    q.elbow = common::DegToRad(-90 + 70 * u(rng));
    q.wrist = common::DegToRad(80 * u(rng));
    const TargetPositions p_BT = TargetsOf(arm::ForwardKinematics(arm.geometry, q));
    const auto yaw = MeasureBaseYaw(p_BT, arm.geometry.target_offset);
    ASSERT_TRUE(yaw.has_value());
    EXPECT_NEAR(*yaw, q.base, 1e-10);
    const MeasuredAngles m = MeasureJointAngles(p_BT, *yaw);
    ASSERT_TRUE(m.shoulder && m.elbow && m.wrist);
    EXPECT_NEAR(*m.shoulder, q.shoulder, 1e-10);
    EXPECT_NEAR(*m.elbow, q.elbow, 1e-10);
    EXPECT_NEAR(*m.wrist, q.wrist, 1e-10);
  }
}

TEST(AngleMeasurementTest, MissingTargetsLeaveTheirAnglesUnmeasured) {
  const arm::ArmModel arm = arm::Al5dPreset();
  TargetPositions p_BT = TargetsOf(arm::ForwardKinematics(arm.geometry, {0.3, 1.2, -1.4, 0.2}));
  p_BT[static_cast<int>(arm::Target::kTool)].reset();
  MeasuredAngles m = MeasureJointAngles(p_BT, 0.3);
  EXPECT_TRUE(m.shoulder && m.elbow);
  EXPECT_FALSE(m.wrist);
  p_BT[static_cast<int>(arm::Target::kShoulder)].reset();
  // The base yaw still comes from the other targets.
  const auto yaw = MeasureBaseYaw(p_BT, arm.geometry.target_offset);
  ASSERT_TRUE(yaw.has_value());
  EXPECT_NEAR(*yaw, 0.3, 1e-10);
  m = MeasureJointAngles(p_BT, 0.3);
  EXPECT_FALSE(m.shoulder || m.elbow);
  EXPECT_FALSE(MeasureBaseYaw(TargetPositions{}, 0.044).has_value());
}

}  // namespace
}  // namespace tofarm::calib
