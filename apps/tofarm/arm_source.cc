#include "apps/tofarm/arm_source.h"

#include <stdexcept>

#include "tofarm/calib/calibration_file.h"

namespace tofarm::apps {

void AddArmSourceOptions(CLI::App* sub, std::string& arm_file, std::string& calibration_file) {
  auto* arm_opt = sub->add_option("--arm", arm_file,
                                  "Arm model YAML (docs/arm.md); "
                                  "default: the al5d preset");
  auto* calib_opt = sub->add_option("--calibration", calibration_file,
                                    "Calibration file: its arm model and X_CB");
  arm_opt->excludes(calib_opt);
}

ArmSource LoadArmSource(const std::string& command, const std::string& arm_file,
                        const std::string& calibration_file, const std::string& frame) {
  ArmSource source{arm::Al5dPreset(), std::nullopt};
  if (!arm_file.empty()) source.arm = arm::LoadArmModel(arm_file);
  if (!calibration_file.empty()) {
    const calib::Calibration calibration = calib::LoadCalibration(calibration_file);
    source.arm = calibration.arm;
    source.X_CB = calibration.X_CB;
  }
  if (frame == "camera" && !source.X_CB) {
    throw std::invalid_argument(command +
                                ": --frame camera needs --calibration FILE (the camera-to-base "
                                "transform X_CB)");
  }
  return source;
}

}  // namespace tofarm::apps
