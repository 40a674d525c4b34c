#include "tofarm/arm/pulse_check.h"

#include <gtest/gtest.h>

namespace tofarm::arm {
namespace {

TEST(PulseWidthsViolation, AcceptsTheHomePose) {
  EXPECT_EQ(PulseWidthsViolation(Al5dPreset(), {1500, 1500, 1500, 1500, 1500}), std::nullopt);
}

TEST(PulseWidthsViolation, NamesAPulseOutsideTheServoRange) {
  const auto why = PulseWidthsViolation(Al5dPreset(), {1500, 2600, 1500, 1500, 1500});
  ASSERT_TRUE(why);
  EXPECT_EQ(*why, "'shoulder=2600': outside the shoulder servo's range [500, 2500] µs");
}

TEST(PulseWidthsViolation, NamesAnAngleOutsideTheJointLimits) {
  ArmModel arm = Al5dPreset();
  arm.servo(Joint::kElbow).max_angle_deg = -10;  // 1500 µs is -90°; 2500 µs is 0°
  const auto why = PulseWidthsViolation(arm, {1500, 1500, 2500, 1500, 1500});
  ASSERT_TRUE(why);
  EXPECT_EQ(why->rfind("'elbow=2500': elbow angle", 0), 0u) << *why;
}

TEST(PulseWidthsViolation, ChecksTheGripperOnlyWhenAsked) {
  const PulseWidths pulses{1500, 1500, 1500, 1500, 400};
  EXPECT_EQ(PulseWidthsViolation(Al5dPreset(), pulses), std::nullopt);
  const auto why = PulseWidthsViolation(Al5dPreset(), pulses, kJointCount);
  ASSERT_TRUE(why);
  EXPECT_EQ(*why, "'gripper=400': outside the gripper servo's range [500, 2500] µs");
}

}  // namespace
}  // namespace tofarm::arm
