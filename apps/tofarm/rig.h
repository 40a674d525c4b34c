#pragma once
/// The arm and the camera a moving command drives: the simulated cell (`--scene FILE`, or
/// the embedded default scene) or a real SSC-32 on a serial port (`--port DEVICE [--baud N]`;
/// no live camera yet, so no closed-loop correction there). Both go through the same
/// control::ServoController interface and the same joint commander. On a board, Ctrl-C
/// (SIGINT/SIGTERM) stops the arm: the controller is an InterruptibleController on the
/// program's stop request, and the interruption reaches main as control::Interrupted.

#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/json.h"
#include "tofarm/control/interruptible_controller.h"
#include "tofarm/control/serial_port.h"
#include "tofarm/control/ssc32_controller.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::apps {

struct RigFlags {
  std::string scene_file;
  std::string port;
  int baud = 9600;  ///< the SSC-32U's factory rate
};

/// Adds the mutually exclusive `--scene FILE` and `--port DEVICE`, and `--baud N`.
void AddRigOptions(CLI::App* sub, RigFlags& flags);

class Rig {
 public:
  /// Opens the simulator or the serial port. On a port, asks the board for its version
  /// first and throws std::runtime_error naming the device when nothing answers (nothing is
  /// sent to the servos then). The SSC-32's pulse limits are set from `arm`'s servos.
  static std::unique_ptr<Rig> Open(const RigFlags& flags, const arm::ArmModel& arm);

  control::ServoController& controller();
  /// The camera, nullptr when there is none (a real board without a live camera).
  tof::Camera* camera();
  /// The simulated cell, nullptr on real hardware.
  sim::Simulation* simulation() { return simulation_.get(); }
  /// Where the arm is parked for a background and for finding objects: the scene's initial
  /// pulse widths in the simulator, the home pose (`tofarm home`) on a board.
  arm::PulseWidths rest_pulses() const;
  /// "simulator: <scene>" or "SSC-32 on <device> at <baud> baud (<version>)".
  const std::string& description() const { return description_; }

 private:
  std::unique_ptr<sim::Simulation> simulation_;
  std::unique_ptr<control::SerialPort> port_;
  std::unique_ptr<control::Ssc32Controller> board_;
  std::string description_;
  /// The board's controller under the SIGINT/SIGTERM stop request: what controller() gives.
  std::unique_ptr<control::InterruptibleController> interruptible_;
};

/// {"base": us, ...} for the JSON outputs.
common::Json PulseJson(const arm::PulseWidths& pulses);
/// [x, y, z] in mm.
common::Json PointJsonMm(const common::Vector3& p);

}  // namespace tofarm::apps
