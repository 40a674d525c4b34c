#pragma once
/// The arm and the camera a moving command drives: the simulated cell (`--scene FILE`, or
/// the embedded default scene), a real SSC-32 on a serial port (`--port DEVICE [--baud N]`)
/// with a live SR4000 (`--camera sr4000:...`) or without a camera, or a recorded session
/// played back (`--camera replay:DIR`: no arm, no camera; every command is checked against the
/// recorded ones). With `--record DIR` every command and capture goes into a session folder
/// (tofarm::session, docs/formats.md). All go through the same control::ServoController and
/// tof::Camera interfaces and the same joint commander. On a board, Ctrl-C (SIGINT/SIGTERM)
/// stops the arm: the controller is an InterruptibleController on the program's stop request,
/// and the interruption reaches main as control::Interrupted.

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "apps/tofarm/camera_source.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/common/json.h"
#include "tofarm/control/interruptible_controller.h"
#include "tofarm/control/serial_port.h"
#include "tofarm/control/ssc32_controller.h"
#include "tofarm/session/playback.h"
#include "tofarm/session/recording.h"
#include "tofarm/session/session_writer.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::apps {

struct RigFlags {
  std::string scene_file;
  std::string port;
  int baud = 9600;  ///< the SSC-32U's factory rate
  std::string camera = "sim";
  Sr4000Flags sr4000;
  std::string record;  ///< --record DIR; empty: nothing recorded
};

/// Adds the mutually exclusive `--scene FILE` and `--port DEVICE`, and `--baud N`.
void AddRigOptions(CLI::App* sub, RigFlags& flags);
/// AddRigOptions, `--camera SPEC` with the SR4000's settings (AddCameraOptions) and
/// `--record DIR`: for the commands that capture.
void AddCapturingRigOptions(CLI::App* sub, RigFlags& flags);

/// Adds `--record DIR` alone.
void AddRecordOption(CLI::App* sub, std::string& dir);

/// The manifest header of a session recorded by `command` from `source` with the camera
/// `spec` (its description and `model`); the SR4000's settings when it is live.
session::Manifest SessionHeader(const std::string& command, const std::string& source, const CameraSpec& spec,
                                const Sr4000Flags& sr4000, const std::string& camera_description,
                                const tof::CameraModel& model);

class Rig {
 public:
  /// Opens what `flags` name for `command` ("goto", "pick", ...). A live camera opens before
  /// the port, and on a port the board is asked for its version first: std::runtime_error
  /// naming the device or the camera when either does not answer (nothing is sent to the
  /// servos then). The SSC-32's pulse limits are set from `arm`'s servos. Throws
  /// std::invalid_argument for a combination that cannot work (a live camera without the
  /// real arm, a replay with --port or --scene or --record), std::runtime_error for a replay
  /// folder that is not a session of `command`, and as SessionWriter::Create for --record.
  static std::unique_ptr<Rig> Open(const RigFlags& flags, const arm::ArmModel& arm, const std::string& command);
  /// The camera alone, for a command that captures without moving the arm (`background`,
  /// `find-object`, `targets`): `--camera sim` builds the simulated cell from `scene()` (the
  /// command's scene), a live SR4000 opens without a board, a replay plays its captures;
  /// `--port` is not used. Throws as Open.
  static std::unique_ptr<Rig> OpenCamera(const RigFlags& flags, const std::string& command,
                                         const std::function<sim::Scene()>& scene);
  ~Rig();

  /// The servo controller. Throws std::logic_error for a rig opened by OpenCamera on a live
  /// camera (there is no arm).
  control::ServoController& controller();
  /// The camera, nullptr when there is none (a real board without a live camera).
  tof::Camera* camera();
  /// The simulated cell, nullptr on real hardware and on a replay.
  sim::Simulation* simulation() { return simulation_.get(); }
  /// Where the arm is parked for a background and for finding objects: the scene's initial
  /// pulse widths in the simulator, the home pose (`tofarm home`) on a board or in a replay.
  arm::PulseWidths rest_pulses() const;
  /// The session being recorded, nullptr without --record.
  session::SessionWriter* recording() { return writer_.get(); }
  /// True when a recorded session is being played back.
  bool replaying() const { return playback_ != nullptr; }
  /// "simulator: <scene>", "SSC-32 on <device> at <baud> baud (<version>)[, <camera>]" or
  /// "replay of <DIR> (recorded from <source>)".
  const std::string& description() const { return description_; }

  /// Notes `key` = `value` in the recording's invocation (nothing without --record): what a
  /// replay needs that is not a command or a capture (e.g. the simulated gripper's pulses).
  void Note(const std::string& key, const std::string& value);
  /// On a replay, the value the recording noted under `key`; nullopt otherwise.
  std::optional<std::string> Noted(const std::string& key) const;
  /// On a replay, the recording's `true` or `false` under `key` (session::Manifest::NotedFlag;
  /// std::invalid_argument naming the session and the key for any other text); nullopt
  /// otherwise.
  std::optional<bool> NotedFlag(const std::string& key) const;
  /// The targets' rim background for this rig's captures (targets::CentroidConfig::
  /// two_surface_background): on a replay the recording's invocation.two_surface_background
  /// (absent, as in goto and pick sessions recorded before 2026-12-25 09:30 UTC: false, the one
  /// level they were found with; neither true nor false: std::invalid_argument naming the key),
  /// else `otherwise`, noted for a recording.
  bool TwoSurfaceBackground(bool otherwise);
  /// The command ended normally: the recording is marked finished; a replay must have used
  /// every recorded capture and command (std::runtime_error naming the session otherwise).
  /// Only the first call does anything.
  void Finish();

 private:
  std::unique_ptr<sim::Simulation> simulation_;
  std::unique_ptr<tof::MesaSrCamera> sr4000_;
  std::unique_ptr<control::SerialPort> port_;
  std::unique_ptr<control::Ssc32Controller> board_;
  std::string description_;
  /// The board's controller under the SIGINT/SIGTERM stop request.
  std::unique_ptr<control::InterruptibleController> interruptible_;
  std::unique_ptr<session::Playback> playback_;
  std::unique_ptr<session::PlaybackCamera> playback_camera_;
  std::unique_ptr<session::PlaybackController> playback_controller_;
  std::unique_ptr<session::SessionWriter> writer_;
  std::unique_ptr<session::RecordingController> recording_controller_;
  std::unique_ptr<session::RecordingCamera> recording_camera_;
  bool finished_ = false;
  /// Opens the session of `spec` (a replay) for `command`.
  void OpenReplay(const RigFlags& flags, const CameraSpec& spec, const std::string& command);
  /// Starts recording into flags.record (nothing when it is empty).
  void StartRecording(const RigFlags& flags, const CameraSpec& spec, const std::string& command);
};

/// {"base": us, ...} for the JSON outputs.
common::Json PulseJson(const arm::PulseWidths& pulses);
/// [x, y, z] in mm.
common::Json PointJsonMm(const common::Vector3& p);

}  // namespace tofarm::apps
