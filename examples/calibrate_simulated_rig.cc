// Calibrate a rig through the library API: the paper's procedure (base rotations, one sweep
// per servo, joint refinement, validation) on any control::ServoController and tof::Camera.
// Here the rig is the simulator's embedded default scene; with real hardware the same
// calib::Calibrate call takes an Ssc32Controller and a live camera instead.
//
//   calibrate_simulated_rig [OUT.yaml]
#include <cstdio>
#include <exception>

#include "tofarm/arm/arm_model.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/sim/simulation.h"

int main(int argc, char** argv) {
  using namespace tofarm;
  try {
    // The rig: a simulated AL5D on an SSC-32 and a simulated SR4000.
    sim::Simulation rig(sim::DefaultScene());
    control::ServoController& servos = rig.controller();
    tof::Camera& camera = rig.camera();

    // What we know about the arm before calibrating: the AL5D preset (or an arm file).
    const arm::ArmModel nominal = arm::Al5dPreset();
    const calib::FindTargetsFn find_targets = calib::MakeTargetFinder(camera.model(), nominal);

    const calib::CalibrationRun run =
        calib::Calibrate(servos, camera, nominal, find_targets, calib::ProcedureConfig{},
                         calib::EstimatorConfig{});
    const calib::Calibration& c = run.estimate.calibration;
    std::printf("%d moves, %d captures; validation %.3f mm RMS, %.3f mm max over %d poses\n",
                run.procedure.moves, run.procedure.captures, c.validation_rms_mm,
                c.validation_max_mm, c.validation_poses);
    for (int j = 0; j < arm::kKinematicJointCount; ++j) {
      const arm::ServoMap& s = c.arm.servos[j];
      std::printf("%-8s gain %.5f deg/us, offset %8.3f deg\n",
                  std::string(arm::JointName(static_cast<arm::Joint>(j))).c_str(), s.gain_deg_per_us,
                  s.offset_deg);
    }
    if (!run.estimate.accepted) {
      for (const auto& why : run.estimate.refusals) std::printf("refused: %s\n", why.c_str());
      return 3;
    }
    if (argc > 1) {
      calib::SaveCalibration(c, argv[1]);
      std::printf("wrote %s\n", argv[1]);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "calibrate_simulated_rig: %s\n", e.what());
    return 1;
  }
}
