// tofarm move and tofarm home: send pulse widths to the arm through the joint commander (its
// limits, its refusals), on the simulated cell or a real SSC-32.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "apps/tofarm/arm_source.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/rig.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/json.h"
#include "tofarm/control/joint_commander.h"

namespace tofarm::apps {
namespace {

using common::Json;

struct MoveFlags {
  std::string arm_file;
  std::string calibration_file;
  RigFlags rig;
  std::string pulse;
  std::optional<double> move_time_s;
  bool approach = false;
  bool json = false;
};

// Sends `pulses` (checked first: nothing moves when refused) and prints the outcome.
void Send(const std::string& command, const MoveFlags& flags, const arm::PulseWidths& pulses,
          double move_time_s, bool approach, int& exit_code) {
  const ArmSource source = LoadArmSource(command, flags.arm_file, flags.calibration_file, "base");
  control::CommanderConfig config;
  config.move_time_s = move_time_s;
  config.move_timeout_s = move_time_s + 10.0;
  if (!approach) config.approach_us = 0;
  // Refuse before opening the port: nothing reaches the board for a pose a limit forbids.
  const auto refusal = control::CheckApproach(source.arm, pulses, config.approach_us);
  std::unique_ptr<Rig> rig;
  int moves = 0;
  if (!refusal) {
    rig = Rig::Open(flags.rig, source.arm, command);
    control::JointCommander commander(rig->controller(), source.arm, config);
    if (approach) {
      commander.Approach(pulses);
    } else {
      commander.MoveTo(pulses);
    }
    moves = commander.moves();
  }
  exit_code = refusal ? kExitNoAnswer : kExitOk;
  std::optional<common::Vector3> tcp_C;
  if (rig && rig->simulation()) tcp_C = rig->simulation()->Truth().tcp_C;
  const arm::ArmPoints p_B = arm::ForwardKinematics(source.arm.geometry, arm::AnglesFromPulses(source.arm, pulses));
  if (flags.json) {
    Json out = Json::MakeObject();
    out.Set("moved", !refusal)
        .Set("reason", refusal ? Json("refused: " + refusal->message()) : Json())
        .Set("pulse_us", PulseJson(pulses))
        .Set("moves", moves)
        .Set("predicted_tcp_B_mm", PointJsonMm(p_B.tcp))
        .Set("rig", rig ? Json(rig->description()) : Json());
    if (source.X_CB) out.Set("predicted_tcp_C_mm", PointJsonMm(*source.X_CB * p_B.tcp));
    if (tcp_C) out.Set("truth_tcp_C_mm", PointJsonMm(*tcp_C));
    std::cout << out.Dump(2) << "\n";
    return;
  }
  if (refusal) {
    std::printf("%s: not moved: refused: %s\n", command.c_str(), refusal->message().c_str());
    return;
  }
  std::printf("%s: sent ", command.c_str());
  for (const arm::Joint j : arm::kAllJoints) {
    std::printf("%s=%.0f ", std::string(arm::JointName(j)).c_str(), pulses[static_cast<int>(j)]);
  }
  std::printf("in %d move%s to %s\n", moves, moves == 1 ? "" : "s", rig->description().c_str());
  std::printf("tool centre point by the model: %.1f %.1f %.1f mm in B\n", p_B.tcp.x() * 1e3, p_B.tcp.y() * 1e3,
              p_B.tcp.z() * 1e3);
  if (tcp_C) {
    std::printf("tool centre point (simulator's truth): %.1f %.1f %.1f mm in C\n", tcp_C->x() * 1e3,
                tcp_C->y() * 1e3, tcp_C->z() * 1e3);
  }
}

void AddCommonOptions(CLI::App* sub, MoveFlags& flags) {
  AddArmSourceOptions(sub, flags.arm_file, flags.calibration_file);
  AddRigOptions(sub, flags.rig);
  sub->add_option("--move-time-s", flags.move_time_s, "Duration of the move (the SSC-32's T), s")
      ->check(CLI::Range(0.0, 65.535));
  sub->add_flag("--json", flags.json, "Print the result as JSON");
}

}  // namespace

void AddMoveCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<MoveFlags>();
  CLI::App* sub = app.add_subcommand(
      "move",
      "Send pulse widths through the joint commander: every joint's pulse and angle and the "
      "tool's workspace are checked first (docs/control.md). Exit 3, with nothing sent, when refused.");
  sub->add_option("--pulse", flags->pulse,
                  "Pulse widths, e.g. base=1500,shoulder=1400 (µs; joints not named: 1500)")
      ->required();
  sub->add_flag("--approach", flags->approach,
                "Approach from 40 µs below on every positioning joint, as the calibration does");
  AddCommonOptions(sub, *flags);
  sub->callback([flags, &exit_code] {
    arm::PulseWidths pulses;
    try {
      pulses = arm::ParsePulseAssignments(flags->pulse, arm::NeutralPulses());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("move: --pulse: ") + e.what());
    }
    Send("move", *flags, pulses, flags->move_time_s.value_or(1.0), flags->approach, exit_code);
  });
}

void AddHomeCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<MoveFlags>();
  CLI::App* sub = app.add_subcommand(
      "home",
      "Move the arm slowly to its rest pose (every servo at 1500 µs) through the joint commander.");
  AddCommonOptions(sub, *flags);
  sub->callback([flags, &exit_code] {
    Send("home", *flags, arm::NeutralPulses(), flags->move_time_s.value_or(3.0), false, exit_code);
  });
}

}  // namespace tofarm::apps
