// The simulated calibration starts from the nominal arm a user has, not the simulator's truth:
// a scene whose links are 3 mm off the preset still calibrates, and the refinement then
// estimates the links.
#include "tofarm/studies/simulated_calibration.h"

#include <gtest/gtest.h>

#include "tofarm/common/units.h"

namespace tofarm::studies {
namespace {

TEST(SimulatedCalibrationTest, LinksThreeMillimetresOffNominalAreEstimated) {
  sim::Scene scene = sim::DefaultScene();
  arm::ArmGeometry& g = scene.arm.model.geometry;
  g.shoulder_elbow += 0.003;
  g.elbow_wrist -= 0.003;
  g.target_offset += 0.003;
  *g.tool_target += 0.003;
  sim::Simulation simulation(scene);
  const arm::ArmModel nominal = arm::Al5dPreset();
  ASSERT_NE(nominal.geometry.shoulder_elbow, g.shoulder_elbow);
  calib::ProcedureConfig adaptive;
  adaptive.min_frames_per_capture = 10;
  const calib::CalibrationRun run = CalibrateInSimulation(simulation, nominal, adaptive);
  ASSERT_TRUE(run.estimate.accepted) << (run.estimate.refusals.empty() ? "" : run.estimate.refusals[0]);
  const arm::ArmGeometry& est = run.estimate.calibration.arm.geometry;
  EXPECT_NEAR(est.shoulder_elbow, g.shoulder_elbow, 0.0005);
  EXPECT_NEAR(est.elbow_wrist, g.elbow_wrist, 0.0005);
  EXPECT_NEAR(est.target_offset, g.target_offset, 0.0005);
  EXPECT_NEAR(*est.tool_target, *g.tool_target, 0.0005);
  // Further from the nominal than from the truth: the links were estimated, not kept.
  EXPECT_GT(std::abs(est.shoulder_elbow - nominal.geometry.shoulder_elbow), 0.002);
  EXPECT_GT(std::abs(est.elbow_wrist - nominal.geometry.elbow_wrist), 0.002);
  EXPECT_LT(run.estimate.calibration.validation_rms_mm, 0.5);
  // Adaptive averaging: every pose between the first average and the cap, fewer frames in
  // all than the paper's 50 at every pose, and the counts reported.
  const calib::ProcedureRun& p = run.procedure;
  ASSERT_EQ(p.frames_per_pose.size(), p.data.poses.size());
  int sum = 0;
  for (const int f : p.frames_per_pose) {
    EXPECT_GE(f, 10);
    EXPECT_LE(f, 50);
    sum += f;
  }
  EXPECT_EQ(sum, p.frames);
  EXPECT_LT(p.frames, 50 * p.captures);
  EXPECT_EQ(run.estimate.calibration.procedure.frames, p.frames);
  // The timing model against the simulator's clock, which runs the same moves and settles
  // and its frames at up to 50 frames/s where the model counts the SR4000's 30.
  double moves_and_settles_s = 0;
  for (const calib::PhaseTiming& phase : p.phases) moves_and_settles_s += phase.move_s + phase.settle_s;
  EXPECT_LT(moves_and_settles_s, p.controller_time_s);
  EXPECT_LT(p.controller_time_s, p.real_hardware_s);
}

// Issue #16: the arm's base turned 95° from the camera, so that the first probe (1500 ± 450
// µs) sees the discs too obliquely for a base frame; the wider probe turns the base further
// until it does, and the plan is centred as near where the discs face the camera best (374
// µs, beyond the servo's range) as its base rotation allows. Both plans: the designed one
// narrows its base rotation there and keeps its base and validation poses within
// designed_max_facing_deg of facing (without, its targets went missing in 10 of 32 poses).
TEST(SimulatedCalibrationTest, TheProbeSearchesTheBaseRangeForTheSideFacingTheCamera) {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.base_yaw = common::DegToRad(95);
  for (const calib::PlanKind plan : {calib::PlanKind::kDesigned, calib::PlanKind::kPaper}) {
    sim::Simulation simulation(scene);
    calib::ProcedureConfig config;
    config.plan = plan;
    const calib::CalibrationRun run = CalibrateInSimulation(simulation, arm::Al5dPreset(), config);
    EXPECT_TRUE(run.procedure.refusal.empty()) << run.procedure.refusal;
    int probes = 0;
    for (const calib::PoseObservation& pose : run.procedure.data.poses) probes += pose.role == calib::PoseRole::kProbe;
    EXPECT_GT(probes, 5);
    EXPECT_LT(run.procedure.base_centre_us, 1050);
    ASSERT_TRUE(run.estimate.accepted) << calib::PlanName(plan) << ": " << run.estimate.refusals[0];
  }
}

// The designed plan asked to keep its base rotation within 20° of facing (at 374 µs, beyond
// the servo's range) cannot make its six base poses: refused after the probe, before any move
// of the plan, saying what the user can do.
TEST(SimulatedCalibrationTest, ADesignedPlanWithTooFewFacingPosesIsRefusedAfterTheProbe) {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.base_yaw = common::DegToRad(95);
  sim::Simulation simulation(scene);
  calib::ProcedureConfig config;
  config.designed_max_facing_deg = 20;
  const calib::CalibrationRun run = CalibrateInSimulation(simulation, arm::Al5dPreset(), config);
  EXPECT_FALSE(run.estimate.accepted);
  EXPECT_NE(run.procedure.refusal.find("base rotation"), std::string::npos) << run.procedure.refusal;
  EXPECT_NE(run.procedure.refusal.find("within 20° of where the discs face the camera"), std::string::npos)
      << run.procedure.refusal;
  EXPECT_NE(run.procedure.refusal.find("--plan paper"), std::string::npos) << run.procedure.refusal;
  for (const calib::PoseObservation& pose : run.procedure.data.poses) {
    EXPECT_EQ(pose.role, calib::PoseRole::kProbe);
  }
}

// When no base pulse shows the targets, nothing more moves after the probe and the refusal
// says what the user can do.
TEST(SimulatedCalibrationTest, NoSideFacingTheCameraIsRefusedSayingWhatToDo) {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.base_yaw = common::DegToRad(180);
  sim::Simulation simulation(scene);
  const calib::CalibrationRun run = CalibrateInSimulation(simulation, arm::Al5dPreset());
  EXPECT_FALSE(run.estimate.accepted);
  ASSERT_FALSE(run.estimate.refusals.empty());
  EXPECT_NE(run.estimate.refusals[0].find("no base pulse in the base servo's range [500, 2500] µs shows the targets"),
            std::string::npos)
      << run.estimate.refusals[0];
  EXPECT_NE(run.estimate.refusals[0].find("turn the arm"), std::string::npos) << run.estimate.refusals[0];
  for (const calib::PoseObservation& pose : run.procedure.data.poses) EXPECT_EQ(pose.role, calib::PoseRole::kProbe);
}

TEST(SimulatedCalibrationTest, SceneWithoutArmIsRefused) {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.present = false;
  sim::Simulation simulation(scene);
  EXPECT_THROW(CalibrateInSimulation(simulation, arm::Al5dPreset()), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::studies
