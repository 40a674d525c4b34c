#include "apps/tofarm/rig.h"

#include "apps/tofarm/stop_signal.h"

#include <sys/stat.h>

#include <cstdio>
#include <stdexcept>

namespace tofarm::apps {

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

std::unique_ptr<Rig> Rig::Open(const RigFlags& flags, const arm::ArmModel& arm) {
  auto rig = std::unique_ptr<Rig>(new Rig);
  if (flags.port.empty()) {
    const sim::Scene scene = flags.scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(flags.scene_file);
    if (!scene.arm.present) throw std::invalid_argument("the scene has no arm to move");
    rig->simulation_ = std::make_unique<sim::Simulation>(scene);
    rig->description_ =
        "simulator: " + (flags.scene_file.empty() ? std::string("embedded default scene") : flags.scene_file);
    return rig;
  }
  struct stat st {};
  if (::stat(flags.port.c_str(), &st) != 0) {
    throw std::runtime_error("--port " + flags.port + ": no such device");
  }
  if (!S_ISCHR(st.st_mode)) {
    throw std::runtime_error("--port " + flags.port + ": not a serial device (not a character device)");
  }
  rig->port_ = std::make_unique<control::SerialPort>(flags.port, flags.baud);
  control::Ssc32Options options;
  for (const arm::ServoMap& s : arm.servos) options.channel_limits_us[s.channel] = {s.min_us, s.max_us};
  rig->board_ = std::make_unique<control::Ssc32Controller>(*rig->port_, options);
  const auto version = rig->board_->Version();
  if (!version) {
    throw std::runtime_error("--port " + flags.port + ": no SSC-32 answers at " + std::to_string(flags.baud) +
                             " baud (check the cable, the board's power and its baud rate); nothing was sent");
  }
  rig->interruptible_ = std::make_unique<control::InterruptibleController>(*rig->board_, InstallStopOnSignal());
  rig->description_ = "SSC-32 on " + flags.port + " at " + std::to_string(flags.baud) + " baud (" + *version + ")";
  return rig;
}

control::ServoController& Rig::controller() {
  if (simulation_) return simulation_->controller();
  return *interruptible_;
}

arm::PulseWidths Rig::rest_pulses() const {
  return simulation_ ? simulation_->scene().arm.initial_pulses_us : arm::NeutralPulses();
}

tof::Camera* Rig::camera() { return simulation_ ? &simulation_->camera() : nullptr; }

common::Json PulseJson(const arm::PulseWidths& pulses) {
  common::Json out = common::Json::MakeObject();
  for (const arm::Joint j : arm::kAllJoints) out.Set(std::string(arm::JointName(j)), pulses[static_cast<int>(j)]);
  return out;
}

common::Json PointJsonMm(const common::Vector3& p) {
  return common::Json(common::Json::Array{p.x() * 1e3, p.y() * 1e3, p.z() * 1e3});
}

}  // namespace tofarm::apps
