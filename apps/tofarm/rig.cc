#include "apps/tofarm/rig.h"

#include "apps/tofarm/stop_signal.h"

#include <sys/stat.h>

#include <cstdio>
#include <stdexcept>

namespace tofarm::apps {
namespace {

// The live board on `flags.port`, or a runtime_error naming the device.
void OpenBoard(const RigFlags& flags, const arm::ArmModel& arm, std::unique_ptr<control::SerialPort>& port,
               std::unique_ptr<control::Ssc32Controller>& board, std::string& description) {
  struct stat st {};
  if (::stat(flags.port.c_str(), &st) != 0) {
    throw std::runtime_error("--port " + flags.port + ": no such device");
  }
  if (!S_ISCHR(st.st_mode)) {
    throw std::runtime_error("--port " + flags.port + ": not a serial device (not a character device)");
  }
  port = std::make_unique<control::SerialPort>(flags.port, flags.baud);
  control::Ssc32Options options;
  for (const arm::ServoMap& s : arm.servos) options.channel_limits_us[s.channel] = {s.min_us, s.max_us};
  board = std::make_unique<control::Ssc32Controller>(*port, options);
  const auto version = board->Version();
  if (!version) {
    throw std::runtime_error("--port " + flags.port + ": no SSC-32 answers at " + std::to_string(flags.baud) +
                             " baud (check the cable, the board's power and its baud rate); nothing was sent");
  }
  description = "SSC-32 on " + flags.port + " at " + std::to_string(flags.baud) + " baud (" + *version + ")";
}

}  // namespace

void AddRecordOption(CLI::App* sub, std::string& dir) {
  sub->add_option("--record", dir,
                  "Record the session into the folder DIR (new or empty): every command sent and every "
                  "capture, for --camera replay:DIR and for a report when asking for help (docs/formats.md)");
}

void AddRigOptions(CLI::App* sub, RigFlags& flags) {
  auto* scene = sub->add_option("--scene", flags.scene_file,
                                "Scene YAML file (docs/scene.md) for the simulated cell; "
                                "default: the embedded default scene");
  auto* port = sub->add_option("--port", flags.port,
                               "Serial device of a real SSC-32 (e.g. /dev/ttyUSB0) instead of "
                               "the simulator");
  scene->excludes(port);
  sub->add_option("--baud", flags.baud, "Baud rate of --port: 9600, 19200, 38400, 57600 or 115200")
      ->capture_default_str()
      ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200}));
}

void AddCapturingRigOptions(CLI::App* sub, RigFlags& flags) {
  AddRigOptions(sub, flags);
  AddCameraOptions(sub, flags.camera, flags.sr4000);
  AddRecordOption(sub, flags.record);
}

session::Manifest SessionHeader(const std::string& command, const std::string& source, const CameraSpec& spec,
                                const Sr4000Flags& sr4000, const std::string& camera_description,
                                const tof::CameraModel& model) {
  session::Manifest m;
  m.command = command;
  m.source = source;
  m.camera_spec = spec.text;
  m.camera_description = camera_description;
  if (spec.live()) {
    m.camera_settings = Sr4000Settings(sr4000);
    if (!sr4000.library.empty()) m.invocation["mesasr_library"] = sr4000.library;
  }
  m.camera = model.config();
  return m;
}

void Rig::OpenReplay(const RigFlags& flags, const CameraSpec& spec, const std::string& command) {
  if (!flags.port.empty() || !flags.scene_file.empty() || !flags.record.empty()) {
    throw std::invalid_argument(command + " --camera " + spec.text +
                                " plays the recorded session back: no --port, --scene or --record with it");
  }
  playback_ = std::make_unique<session::Playback>(spec.directory);
  const session::Manifest& m = playback_->manifest();
  if (m.command != command) {
    throw std::runtime_error("--camera " + spec.text + ": the session was recorded by tofarm " + m.command +
                             ", not by tofarm " + command);
  }
  playback_camera_ = std::make_unique<session::PlaybackCamera>(*playback_);
  playback_controller_ = std::make_unique<session::PlaybackController>(*playback_);
  description_ = "replay of " + spec.directory + " (recorded from " + m.source + ")";
}

void Rig::StartRecording(const RigFlags& flags, const CameraSpec& spec, const std::string& command) {
  if (flags.record.empty()) return;
  tof::Camera* device = camera();
  const tof::CameraModel model = device ? device->model() : tof::CameraModel(tof::Sr4000Config());
  const std::string camera_description = sr4000_ ? sr4000_->description() : (device ? "simulated SR4000" : "none");
  writer_ = session::SessionWriter::Create(
      flags.record, SessionHeader(command, description_, spec, flags.sr4000, camera_description, model));
  if (simulation_ || interruptible_) {
    recording_controller_ = std::make_unique<session::RecordingController>(controller(), *writer_);
  }
  if (device) {
    recording_camera_ = std::make_unique<session::RecordingCamera>(*device, *writer_, recording_controller_.get());
  }
}

std::unique_ptr<Rig> Rig::Open(const RigFlags& flags, const arm::ArmModel& arm, const std::string& command) {
  auto rig = std::unique_ptr<Rig>(new Rig);
  const CameraSpec spec = ParseCameraSpec(flags.camera);
  if (spec.kind == CameraSpec::Kind::kReplay) {
    rig->OpenReplay(flags, spec, command);
    return rig;
  }
  if (spec.live() && flags.port.empty()) {
    throw std::invalid_argument(command + " --camera " + spec.text +
                                " needs the real arm it sees: --port DEVICE (the simulated arm is not in front of "
                                "a real camera)");
  }
  if (flags.port.empty()) {
    const sim::Scene scene = flags.scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(flags.scene_file);
    if (!scene.arm.present) throw std::invalid_argument("the scene has no arm to move");
    rig->simulation_ = std::make_unique<sim::Simulation>(scene);
    rig->description_ =
        "simulator: " + (flags.scene_file.empty() ? std::string("embedded default scene") : flags.scene_file);
  } else {
    // The camera first: a camera that cannot be opened sends nothing to the board.
    if (spec.live()) rig->sr4000_ = OpenSr4000(spec, flags.sr4000);
    OpenBoard(flags, arm, rig->port_, rig->board_, rig->description_);
    rig->interruptible_ = std::make_unique<control::InterruptibleController>(*rig->board_, InstallStopOnSignal());
    if (rig->sr4000_) rig->description_ += ", " + rig->sr4000_->description();
  }
  rig->StartRecording(flags, spec, command);
  return rig;
}

std::unique_ptr<Rig> Rig::OpenCamera(const RigFlags& flags, const std::string& command,
                                     const std::function<sim::Scene()>& scene) {
  auto rig = std::unique_ptr<Rig>(new Rig);
  const CameraSpec spec = ParseCameraSpec(flags.camera);
  if (spec.kind == CameraSpec::Kind::kReplay) {
    rig->OpenReplay(flags, spec, command);
    return rig;
  }
  if (spec.live()) {
    if (!flags.scene_file.empty()) {
      throw std::invalid_argument(command + " --camera " + spec.text + " looks at the real cell: no --scene with it");
    }
    rig->sr4000_ = OpenSr4000(spec, flags.sr4000);
    rig->description_ = rig->sr4000_->description();
  } else {
    rig->simulation_ = std::make_unique<sim::Simulation>(scene());
    rig->description_ =
        "simulator: " + (flags.scene_file.empty() ? std::string("embedded default scene") : flags.scene_file);
  }
  rig->StartRecording(flags, spec, command);
  return rig;
}

Rig::~Rig() = default;

control::ServoController& Rig::controller() {
  if (recording_controller_) return *recording_controller_;
  if (playback_controller_) return *playback_controller_;
  if (simulation_) return simulation_->controller();
  if (!interruptible_) throw std::logic_error("Rig::controller: this rig has a camera and no arm");
  return *interruptible_;
}

arm::PulseWidths Rig::rest_pulses() const {
  return simulation_ ? simulation_->scene().arm.initial_pulses_us : arm::NeutralPulses();
}

tof::Camera* Rig::camera() {
  if (recording_camera_) return recording_camera_.get();
  if (playback_camera_) return playback_camera_.get();
  if (simulation_) return &simulation_->camera();
  return sr4000_.get();
}

void Rig::Note(const std::string& key, const std::string& value) {
  if (writer_) writer_->Note(key, value);
}

std::optional<std::string> Rig::Noted(const std::string& key) const {
  if (!playback_) return std::nullopt;
  return playback_->manifest().Noted(key);
}

std::optional<bool> Rig::NotedFlag(const std::string& key) const {
  if (!playback_) return std::nullopt;
  try {
    return playback_->manifest().NotedFlag(key);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(description_ + ": manifest.json: " + e.what());
  }
}

bool Rig::TwoSurfaceBackground(bool otherwise) {
  constexpr const char* kKey = "two_surface_background";
  if (!playback_) {
    Note(kKey, otherwise ? "true" : "false");
    return otherwise;
  }
  return NotedFlag(kKey).value_or(false);
}

void Rig::Finish() {
  if (finished_) return;
  finished_ = true;
  if (writer_) writer_->Finish();
  if (playback_ && (playback_->captures_left() > 0 || playback_->commands_left() > 0)) {
    throw std::runtime_error("replay " + playback_->dir().string() + ": the command ended with " +
                             std::to_string(playback_->captures_left()) + " captures and " +
                             std::to_string(playback_->commands_left()) +
                             " commands of the session unused (the run is not the one recorded)");
  }
}

common::Json PulseJson(const arm::PulseWidths& pulses) {
  common::Json out = common::Json::MakeObject();
  for (const arm::Joint j : arm::kAllJoints) out.Set(std::string(arm::JointName(j)), pulses[static_cast<int>(j)]);
  return out;
}

common::Json PointJsonMm(const common::Vector3& p) {
  return common::Json(common::Json::Array{p.x() * 1e3, p.y() * 1e3, p.z() * 1e3});
}

}  // namespace tofarm::apps
