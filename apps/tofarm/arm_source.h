#pragma once
// Where `ik` and `fk` get their arm from: --arm FILE, --calibration FILE (its calibrated arm
// model and X_CB), or the al5d preset.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/geometry.h"

namespace tofarm::apps {

struct ArmSource {
  arm::ArmModel arm;
  /// The camera-to-base transform, known only from a calibration file.
  std::optional<common::RigidTransform> X_CB;
};

/// Adds the mutually exclusive `--arm FILE` and `--calibration FILE` options to `sub`.
void AddArmSourceOptions(CLI::App* sub, std::string& arm_file, std::string& calibration_file);

/// Loads the arm named by the flags (at most one of the two files may be given). Throws
/// std::invalid_argument when `frame` is "camera" and no calibration gives X_CB; `command`
/// names the subcommand in that message.
ArmSource LoadArmSource(const std::string& command, const std::string& arm_file,
                        const std::string& calibration_file, const std::string& frame);

}  // namespace tofarm::apps
