// The markerless calibration on the simulated cell: the SR4000's mixed (flying) pixels at the
// arm's silhouette are in the clouds (4 × 4 sub-rays a pixel), and the fit still finds the
// tool centre point within its figure. About 4 s: 20 designed poses at 2 frames each.
#include "tofarm/markerless/markerless_calibration.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tofarm/common/units.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/studies/simulated_calibration.h"

namespace tofarm::markerless {
namespace {

using common::RigidTransform;
using common::Vector3;

TEST(MarkerlessCalibrationTest, FitsThroughTheSilhouettesFlyingPixels) {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.discs = false;
  scene.arm.shape = arm::ShapeKind::kAl5d;
  scene.camera.sensor.integration_time_ms = 15;
  ASSERT_GT(scene.camera.sensor.supersampling, 1);  // mixed pixels at every silhouette
  const arm::ArmModel nominal = arm::Al5dPreset();
  // The true maps differ from the nominal ones, as a real arm's do.
  const double dg[4] = {0.03, -0.04, 0.02, -0.03}, doff[4] = {2, -5, 4, 6};
  for (int j = 0; j < 4; ++j) {
    scene.arm.model.servos[j].gain_deg_per_us *= 1 + dg[j];
    scene.arm.model.servos[j].offset_deg += doff[j];
  }
  sim::Simulation simulation(scene);
  const RigidTransform true_X_CB = simulation.Truth().X_CB();
  const RigidTransform prior = common::MakeTransform(
      true_X_CB.linear() * Eigen::AngleAxisd(common::DegToRad(20), Vector3::UnitZ()).toRotationMatrix(),
      true_X_CB.translation() + Vector3(0.010, -0.008, 0.010));
  const arm::ArmShape shape = arm::Al5dShape(nominal.geometry, scene.arm.base_position_W.z(), scene.arm.GripperOpening(0));
  calib::ProcedureConfig procedure = MarkerlessProcedure(2);
  procedure.plan = calib::PlanKind::kDesigned;
  procedure.designed_min_poses = 5;
  procedure.designed_max_fit_poses = 20;
  procedure.validation_poses = 3;
  MarkerlessConfig config;
  config.fit.max_points_per_pose = 250;
  config.fit.coarse_yaw_steps = 12;
  const MarkerlessRun run =
      CalibrateMarkerless(simulation.controller(), simulation.camera(), nominal, shape, prior, procedure, config);
  ASSERT_TRUE(run.fit.converged) << run.fit.message;

  // Flying pixels: points near the arm (within 0.5 m of B, above the table) that lie 8–60 mm
  // off the arm's true surface; the scene holds nothing else there.
  const RigidTransform X_BC = true_X_CB.inverse();
  int flying = 0;
  for (const PoseCloud& pc : run.fit_clouds) {
    const arm::JointAngles q = arm::AnglesFromPulses(scene.arm.model, pc.pulses);
    for (const Vector3& p_C : pc.p_C) {
      const Vector3 p_B = X_BC * p_C;
      if (p_B.norm() > 0.45 || p_B.z() < -0.070 + 0.015) continue;
      const double d = std::abs(ShapeDistance(shape, nominal.geometry, q, p_B));
      if (d > 0.008 && d < 0.060) ++flying;
    }
  }
  EXPECT_GT(flying, 100) << "the clouds should hold the silhouette's mixed pixels";

  const calib::CalibrationErrors errors = studies::EvaluateInSimulation(simulation, run.calibration, 20, 3);
  // The study's bar is 3 mm with 5 frames at each of 40 poses (bench/markerless_study); with 2
  // frames at 20 poses this run measured 3.10 mm.
  EXPECT_LT(errors.tcp_rms_mm, 4.0) << flying << " flying points";
  EXPECT_LT(errors.base_axis_error_deg, 1.0);
}

}  // namespace
}  // namespace tofarm::markerless
