#include "tofarm/control/interruptible_controller.h"

#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <vector>

#include "tofarm/control/joint_commander.h"

namespace tofarm::control {
namespace {

// A controller whose moves never finish on their own; a hook runs on every wait slice.
class SlowController final : public ServoController {
 public:
  void Move(const std::vector<ChannelPulse>& pulses, double) override { moves.push_back(pulses); }
  void Stop(const std::vector<int>& channels) override { stops.push_back(channels); }
  bool WaitUntilDone(double timeout_s) override {
    ++waits;
    if (on_wait) on_wait();
    now_ += timeout_s;
    return finishes;
  }
  void Sleep(double s) override {
    ++sleeps;
    if (on_wait) on_wait();
    now_ += s;
  }
  double Now() const override { return now_; }

  std::vector<std::vector<ChannelPulse>> moves;
  std::vector<std::vector<int>> stops;
  int waits = 0, sleeps = 0;
  bool finishes = false;
  std::function<void()> on_wait;

 private:
  double now_ = 0;
};

TEST(InterruptibleControllerTest, ARaisedFlagStopsTheMoveInProgressAndSendsNoOther) {
  SlowController inner;
  std::atomic<bool> stop{false};
  inner.on_wait = [&] {
    if (inner.waits == 3) stop = true;  // Ctrl-C while the arm moves
  };
  InterruptibleController c(inner, stop);
  c.Move({{3, 1500}, {7, 1600}}, 2.0);
  EXPECT_THROW(c.WaitUntilDone(10.0), Interrupted);
  EXPECT_EQ(inner.waits, 3);  // within one slice of the flag
  ASSERT_EQ(inner.stops.size(), 1u);
  EXPECT_EQ(inner.stops[0], (std::vector<int>{3, 7}));
  EXPECT_THROW(c.Move({{3, 1400}}, 1.0), Interrupted);
  EXPECT_EQ(inner.moves.size(), 1u);  // nothing more is sent
  EXPECT_THROW(c.Sleep(1.0), Interrupted);
}

TEST(InterruptibleControllerTest, WithoutTheFlagItWaitsAndTimesOutLikeTheControllerItWraps) {
  SlowController inner;
  std::atomic<bool> stop{false};
  InterruptibleController c(inner, stop, 0.05);
  c.Move({{0, 1500}}, 1.0);
  EXPECT_FALSE(c.WaitUntilDone(0.3));
  EXPECT_EQ(inner.waits, 6);
  EXPECT_TRUE(inner.stops.empty());
  inner.finishes = true;
  EXPECT_TRUE(c.WaitUntilDone(0.3));
  c.Sleep(0.12);
  EXPECT_EQ(inner.sleeps, 3);
  EXPECT_NEAR(c.Now(), 0.3 + 0.05 + 0.12, 1e-12);
  EXPECT_THROW(InterruptibleController(inner, stop, 0.0), std::invalid_argument);
}

TEST(InterruptibleControllerTest, UnderTheCommanderAnInterruptedSettleStopsEveryJoint) {
  SlowController inner;
  inner.finishes = true;
  std::atomic<bool> stop{false};
  InterruptibleController c(inner, stop);
  const arm::ArmModel arm = arm::Al5dPreset();
  JointCommander commander(c, arm);
  commander.MoveTo(arm::NeutralPulses());
  inner.on_wait = [&] { stop = true; };
  EXPECT_THROW(commander.Settle(1.0), Interrupted);
  ASSERT_EQ(inner.stops.size(), 1u);
  EXPECT_EQ(inner.stops[0].size(), 5u);
  EXPECT_THROW(commander.MoveTo(arm::NeutralPulses()), Interrupted);
  EXPECT_EQ(inner.moves.size(), 2u);  // the first move's overshoot and the pose
}

}  // namespace
}  // namespace tofarm::control
