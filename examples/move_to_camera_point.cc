// Move the arm's tool centre point to a point given in camera coordinates, through the joint
// commander: inverse kinematics in the calibrated arm's base frame, every joint checked
// against the limits and the workspace, the pose approached from below as the calibration
// measured it. The rig is the simulator, so the landed error can be read from its truth.
//
//   move_to_camera_point CALIBRATION.yaml [X_MM Y_MM Z_MM [PITCH_DEG]]
// Without a point: 40 mm in front of the tool centre point at the arm's rest pose.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "tofarm/arm/kinematics.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/units.h"
#include "tofarm/control/joint_commander.h"
#include "tofarm/sim/simulation.h"

int main(int argc, char** argv) {
  using namespace tofarm;
  if (argc < 2) {
    std::fprintf(stderr, "usage: move_to_camera_point CALIBRATION.yaml [X_MM Y_MM Z_MM [PITCH_DEG]]\n");
    return 2;
  }
  try {
    const calib::Calibration c = calib::LoadCalibration(argv[1]);
    sim::Simulation rig(sim::DefaultScene());

    common::Vector3 p_CE;
    double pitch = common::DegToRad(-30);
    if (argc >= 5) {
      p_CE = common::Vector3(std::atof(argv[2]), std::atof(argv[3]), std::atof(argv[4])) * 1e-3;
      if (argc >= 6) pitch = common::DegToRad(std::atof(argv[5]));
    } else {
      const arm::ArmPoints rest =
          arm::ForwardKinematics(c.arm.geometry, arm::AnglesFromPulses(c.arm, arm::NeutralPulses()));
      p_CE = c.X_CB * (rest.tcp + common::Vector3(0.04, 0, -0.06));
    }

    const arm::IkResult ik = arm::SolveIk(c.arm, c.X_CB.inverse() * p_CE, pitch);
    if (!ik.reachable) {
      std::printf("unreachable: %s\n", ik.reason.c_str());
      return 3;
    }
    arm::PulseWidths pulses = *ik.solution->pulses;
    pulses[static_cast<int>(arm::Joint::kGripper)] = arm::kNeutralPulseUs;

    control::JointCommander commander(rig.controller(), c.arm);
    if (const auto refusal = commander.CheckApproach(pulses)) {
      std::printf("refused: %s\n", refusal->message().c_str());
      return 3;
    }
    commander.Approach(pulses);
    commander.Settle(0.5);

    const common::Vector3 landed = *rig.Truth().tcp_C;
    std::printf("target  %8.2f %8.2f %8.2f mm (camera frame)\n", p_CE.x() * 1e3, p_CE.y() * 1e3,
                p_CE.z() * 1e3);
    std::printf("landed  %8.2f %8.2f %8.2f mm, %.2f mm from the target, %d moves\n",
                landed.x() * 1e3, landed.y() * 1e3, landed.z() * 1e3, (landed - p_CE).norm() * 1e3,
                commander.moves());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "move_to_camera_point: %s\n", e.what());
    return 1;
  }
}
