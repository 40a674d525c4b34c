#include "tofarm/sim/physical_cell.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tofarm/common/units.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::sim {
namespace {

using common::DegToRad;
using common::Vector3;

// Pulse width of a joint angle (deg) by the scene's true map.
double PulseFor(const Scene& s, arm::Joint j, double angle_deg) {
  const arm::ServoMap& m = s.arm.model.servo(j);
  return 1500 + (angle_deg - m.offset_deg) / m.gain_deg_per_us;
}

// The largest distance between the physical cell's target discs (Truth) and where today's
// kinematic world puts them for the servos' angles (droop included), m.
double WorstTargetGap(Simulation& sim) {
  const SimTruth truth = sim.Truth();
  World reference(sim.scene());
  reference.SetJoints(sim.controller().JointAnglesNow(), sim.controller().GripperAngleNow());
  const common::RigidTransform X_CW = truth.X_WC.inverse();
  double worst = 0;
  const std::vector<TargetTruth> ref = reference.Targets();
  EXPECT_EQ(ref.size(), truth.targets_C.size());
  for (std::size_t i = 0; i < ref.size() && i < truth.targets_C.size(); ++i) {
    worst = std::max(worst, (X_CW * ref[i].p_W - truth.targets_C[i].p_C).norm());
  }
  return worst;
}

const std::vector<std::vector<control::ChannelPulse>> kMoves = {
    {{0, 1700}, {1, 1300}, {2, 1650}, {3, 1400}},
    {{0, 1300}, {1, 1650}, {2, 1200}, {3, 1700}, {4, 900}},
    {{0, 1500}, {1, 1100}, {2, 1850}, {3, 1100}, {4, 2300}},
};

// Stepping every millisecond (no fast path), the arm comes to rest where the kinematic model
// puts it: gravity compensation, the set-point and no contact load.
TEST(PhysicalCellTest, SteppedArmAtRestMatchesTheKinematicPose) {
  for (const bool compliant : {false, true}) {
    Scene scene = DefaultScene();
    scene.physics.kinematic_at_rest = false;
    if (compliant) {
      for (int j = 1; j <= 3; ++j) scene.arm.dynamics[j].compliance_deg_per_n_m = 2.0;
    }
    Simulation sim(scene);
    for (const auto& move : kMoves) {
      sim.controller().Move(move, 1.0);
      sim.controller().WaitUntilDone(10);
      sim.controller().Sleep(0.5);
      const double gap = WorstTargetGap(sim);
      EXPECT_LE(gap, 1e-4) << "compliant " << compliant;
      // Far tighter than asked: the servo loop's steady state is the set-point.
      EXPECT_LE(gap, 1e-6) << "compliant " << compliant;
    }
    EXPECT_GE(sim.cell().steps(), 4000);  // every millisecond of the 4.5 s
    EXPECT_EQ(sim.cell().jumps(), 0);
  }
}

// During a motion the stepped arm lags its set-point by little (velocity feed-forward), but it
// is a physical arm: not exactly where the kinematic model is.
TEST(PhysicalCellTest, MidMotionTheArmFollowsItsSetPointClosely) {
  Scene scene = DefaultScene();
  scene.physics.kinematic_at_rest = false;
  Simulation sim(scene);
  sim.controller().Move({{1, 1100}}, 1.0);
  sim.controller().Sleep(0.5);
  const double gap = WorstTargetGap(sim);
  EXPECT_LT(gap, 1e-3);
}

// The fast path (jumps at rest, the last kWindowS of a motion stepped) against stepping
// everything: the same targets at rest and in mid-motion.
TEST(PhysicalCellTest, FastPathEqualsSteppingEverything) {
  Scene fast_scene = DefaultScene(), slow_scene = DefaultScene();
  slow_scene.physics.kinematic_at_rest = false;
  Simulation fast(fast_scene), slow(slow_scene);
  for (const auto& move : kMoves) {
    for (Simulation* s : {&fast, &slow}) {
      s->controller().Move(move, 1.2);
      s->controller().Sleep(0.7);  // mid-motion
    }
    const SimTruth a = fast.Truth(), b = slow.Truth();
    for (std::size_t i = 0; i < a.targets_C.size(); ++i) {
      EXPECT_LT((a.targets_C[i].p_C - b.targets_C[i].p_C).norm(), 1e-6) << "mid-motion";
    }
    for (Simulation* s : {&fast, &slow}) {
      s->controller().WaitUntilDone(10);
      s->controller().Sleep(0.5);
    }
    const SimTruth c = fast.Truth(), d = slow.Truth();
    for (std::size_t i = 0; i < c.targets_C.size(); ++i) {
      EXPECT_LT((c.targets_C[i].p_C - d.targets_C[i].p_C).norm(), 1e-6) << "at rest";
    }
    EXPECT_NEAR(c.gripper_opening, d.gripper_opening, 1e-6);
  }
  EXPECT_GT(fast.cell().jumps(), 0);
  EXPECT_LT(fast.cell().steps(), slow.cell().steps() / 2);
}

SceneObject Box(const std::string& name, const Vector3& size, const Vector3& centre_W,
                double mass) {
  SceneObject o;
  o.name = name;
  o.shape = SceneObject::Shape::kBox;
  o.size = size;
  o.position_W = centre_W;
  o.dynamic = true;
  o.mass = mass;
  return o;
}

const ObjectState& Find(const SimTruth& t, const std::string& name) {
  for (const auto& o : t.objects) {
    if (o.state.name == name) return o.state;
  }
  throw std::runtime_error("no object " + name);
}

TEST(PhysicalCellTest, DynamicObjectFallsAndRestsOnTheTable) {
  Scene scene = DefaultScene();
  scene.objects.push_back(Box("falling", {0.03, 0.03, 0.03}, {0.35, 0.3, 0.10}, 0.05));
  SceneObject fixed = Box("fixed", {0.03, 0.03, 0.03}, {-0.3, 0.3, 0.10}, 0.05);
  fixed.dynamic = false;
  scene.objects.push_back(fixed);
  Simulation sim(scene);
  sim.controller().Sleep(0.05);
  const double z_early = Find(sim.Truth(), "falling").X_WO.translation().z();
  EXPECT_LT(z_early, 0.10 - 0.5 * 9.81 * 0.04 * 0.04);  // falling (≈ g t²/2 after 50 ms)
  sim.controller().Sleep(1.5);
  const SimTruth t = sim.Truth();
  const ObjectState& box = Find(t, "falling");
  EXPECT_NEAR(box.X_WO.translation().z(), 0.015, 5e-4);  // resting on the table top
  EXPECT_NEAR(box.X_WO.translation().x(), 0.35, 1e-3);
  EXPECT_LT(box.v_WO.norm(), 1e-3);
  EXPECT_TRUE(box.dynamic);
  // A fixed object stays where the scene put it, in the air.
  EXPECT_NEAR(Find(t, "fixed").X_WO.translation().z(), 0.10, 1e-12);
  // Resting: the cell stops stepping.
  const long steps = sim.cell().steps();
  sim.controller().Sleep(2.0);
  sim.Truth();
  EXPECT_LT(sim.cell().steps() - steps, 50);
}

// The gripper pointing down, its tool centre point 20 mm above the table at 243.7 mm from
// the base axis (shoulder 60°, elbow −84°, wrist −66°), base yaw `yaw_deg`.
arm::PulseWidths LowPose(const Scene& s, double yaw_deg, double gripper_pulse_us) {
  return {PulseFor(s, arm::Joint::kBase, yaw_deg), PulseFor(s, arm::Joint::kShoulder, 60),
          PulseFor(s, arm::Joint::kElbow, -84), PulseFor(s, arm::Joint::kWrist, -66),
          gripper_pulse_us};
}

TEST(PhysicalCellTest, TheArmPushesADynamicObject) {
  Scene scene = DefaultScene();
  scene.arm.initial_pulses_us = LowPose(scene, 0, 1500);
  const double r = 0.2437, yaw = DegToRad(12);
  scene.objects.push_back(
      Box("pushed", {0.03, 0.03, 0.03}, {r * std::cos(yaw), r * std::sin(yaw), 0.015}, 0.02));
  Simulation sim(scene);
  sim.controller().Sleep(0.5);
  const Vector3 before = Find(sim.Truth(), "pushed").X_WO.translation();
  ASSERT_NEAR(before.z(), 0.015, 5e-4);
  // Swing the base to +30°: the leading finger meets the box and pushes it along.
  sim.controller().Move({{0, PulseFor(scene, arm::Joint::kBase, 30)}}, 2.0);
  sim.controller().WaitUntilDone(10);
  sim.controller().Sleep(1.0);
  const Vector3 after = Find(sim.Truth(), "pushed").X_WO.translation();
  EXPECT_GT(after.y() - before.y(), 0.02);
  EXPECT_NEAR(after.z(), 0.015, 2e-3);  // still on the table
  EXPECT_LT(after.z(), 0.05);
}

// Close on a 10 g box standing between the fingers, lift it and hold it for 10 s: it is
// between the fingers, lifted, and creeps by at most 0.5 mm.
TEST(PhysicalCellTest, HeldTenGramObjectDoesNotCreep) {
  Scene scene = DefaultScene();
  scene.arm.initial_pulses_us = LowPose(scene, 0, scene.arm.gripper.open_us);
  scene.objects.push_back(Box("held", {0.02, 0.02, 0.03}, {0.2437, 0, 0.015}, 0.01));
  Simulation sim(scene);
  sim.controller().Sleep(0.3);
  EXPECT_NEAR(sim.Truth().gripper_opening, scene.arm.gripper.max_opening, 1e-4);
  sim.controller().Move({{4, scene.arm.gripper.closed_us}}, 1.0);
  sim.controller().WaitUntilDone(10);
  sim.controller().Sleep(0.5);
  SimTruth t = sim.Truth();
  EXPECT_NEAR(t.gripper_opening, 0.02, 5e-4);  // stopped by the box, not crushing it
  EXPECT_TRUE(t.objects[0].held());
  const double z0 = Find(t, "held").X_WO.translation().z();
  // Lift: shoulder from 60° to 75°.
  sim.controller().Move({{1, PulseFor(scene, arm::Joint::kShoulder, 75)}}, 1.0);
  sim.controller().WaitUntilDone(10);
  sim.controller().Sleep(1.0);
  t = sim.Truth();
  ASSERT_TRUE(t.objects[0].held());
  EXPECT_GT(Find(t, "held").X_WO.translation().z() - z0, 0.03);
  const Vector3 start = t.objects[0].X_CO.translation() - *t.tcp_C;
  sim.controller().Sleep(10.0);
  t = sim.Truth();
  ASSERT_TRUE(t.objects[0].held());
  const Vector3 end = t.objects[0].X_CO.translation() - *t.tcp_C;
  const double creep = (end - start).norm();
  RecordProperty("creep_10s_mm", std::to_string(creep * 1e3));
  std::printf("creep of the held 10 g box in 10 s: %.4f mm\n", creep * 1e3);
  EXPECT_LE(creep, 0.5e-3);
}

}  // namespace
}  // namespace tofarm::sim
