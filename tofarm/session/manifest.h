#pragma once
/// The manifest of a recorded session (docs/formats.md, `format: tofarm-session/1`):
/// `manifest.json` in the session folder. It says which tofarm recorded the session, with
/// which camera (its settings and its geometry) and arm, for which command and plan, every
/// command sent to the servos with its time and pulses, and every capture taken (each in its
/// own folder of .npy images, capture_file.h). Times `t_s` are the controller's clock, s.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/tof/camera_model.h"

namespace tofarm::session {

/// The value of the manifest's `format` key.
inline constexpr const char* kSessionFormat = "tofarm-session/1";
/// The manifest's file name inside the session folder.
inline constexpr const char* kManifestFile = "manifest.json";

/// One command sent to the servo controller.
struct RecordedCommand {
  enum class Kind { kMove, kStop };
  Kind kind = Kind::kMove;
  double t_s = 0;             ///< controller's clock when it was sent, s
  int after_capture = 0;      ///< captures taken before it was sent
  double move_time_s = 0;     ///< kMove: the group move's time (the SSC-32's T), s
  std::vector<int> channels;  ///< SSC-32 channels
  std::vector<double> pulse_us;  ///< kMove: one per channel, µs
  bool operator==(const RecordedCommand&) const = default;
};

/// One capture: an averaged frame in `folder` (relative to the session folder).
struct RecordedCapture {
  int index = 0;        ///< 1-based, in the order taken
  std::string folder;   ///< e.g. "captures/0001"
  int frames = 0;       ///< frames averaged
  int width = 0, height = 0;
  double timestamp_s = 0;  ///< the frame's timestamp (camera or simulated clock), s
  double t_s = 0;          ///< controller's clock when it was taken, s (0 without a controller)
  std::string time;        ///< wall clock, ISO 8601 UTC
  std::vector<std::string> images;  ///< the .npy images present (capture_file.h names)
};

/// One stretch of recording: the first run, then one per resume.
struct RecordedRun {
  std::string started;  ///< ISO 8601 UTC
  int captures_at_start = 0;
  /// "" while running (or when the program died), "finished", or "interrupted: <why>".
  std::string end;
};

struct Manifest {
  std::string tofarm_version;
  std::string created;  ///< ISO 8601 UTC
  /// The command that recorded it ("calibrate", "goto", ...).
  std::string command;
  /// What the captures and moves came from, e.g. "SSC-32 on /dev/ttyUSB0 ..., SR4000 ...".
  std::string source;
  /// The --camera value ("sim", "sr4000:eth:192.168.1.42"), its description and settings
  /// (name → value, units in the name), and the geometry its frames carry.
  std::string camera_spec;
  std::string camera_description;
  std::map<std::string, double> camera_settings;
  tof::CameraConfig camera;
  /// The nominal arm: "AL5D preset" or the arm file's name; its copy in the session folder
  /// (`arm_file`, e.g. "arm.yaml"), empty for the preset.
  std::string arm_description;
  std::string arm_file;
  /// The plan's identity (e.g. calib::PlanId), empty when the command has none.
  std::string plan_id;
  /// What the command needs to continue or replay (flag name → value as given).
  std::map<std::string, std::string> invocation;
  /// The invocation's value for `key`, nullopt when the session has none.
  std::optional<std::string> Noted(const std::string& key) const {
    const auto it = invocation.find(key);
    if (it == invocation.end()) return std::nullopt;
    return it->second;
  }
  /// The invocation's `true` or `false` under `key`, nullopt when the session has none.
  /// Throws std::invalid_argument "invocation.KEY: 'TEXT' is not true or false" for any other
  /// text (the caller names the session).
  std::optional<bool> NotedFlag(const std::string& key) const;
  std::vector<RecordedRun> runs;
  std::vector<RecordedCommand> commands;
  std::vector<RecordedCapture> captures;
  /// True once the command finished its last capture and move.
  bool finished = false;
};

/// The manifest as JSON text (numbers round-trip exactly).
std::string ManifestJson(const Manifest& manifest);

/// Reads `<dir>/manifest.json`. Throws std::runtime_error naming the folder when it or the
/// manifest does not exist or cannot be read, std::invalid_argument naming the manifest and
/// the key when it is not a tofarm-session/1 manifest (a newer format, a missing key, a
/// value out of range, captures out of order).
Manifest ReadManifest(const std::filesystem::path& dir);

}  // namespace tofarm::session
