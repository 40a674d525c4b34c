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
  const calib::CalibrationRun run = CalibrateInSimulation(simulation, nominal);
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
}

TEST(SimulatedCalibrationTest, SceneWithoutArmIsRefused) {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.present = false;
  sim::Simulation simulation(scene);
  EXPECT_THROW(CalibrateInSimulation(simulation, arm::Al5dPreset()), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::studies
