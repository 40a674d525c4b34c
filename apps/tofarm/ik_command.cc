// tofarm ik: joint angles and pulse widths that put the tool centre point at a target.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/tofarm/arm_source.h"
#include "apps/tofarm/commands.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"
#include "tofarm/common/units.h"

namespace tofarm::apps {
namespace {

using common::DegToRad;
using common::Json;
using common::RadToDeg;

// Pitches tried, in order, when --pitch-deg is absent: from straight down (a grasp from
// above) up to straight up, in 5° steps.
constexpr double kFirstPitchDeg = -90;
constexpr double kLastPitchDeg = 90;
constexpr double kPitchStepDeg = 5;

struct IkFlags {
  std::string arm_file;
  std::string calibration_file;
  std::vector<double> target_mm;
  double pitch_deg = 0;
  std::string frame = "base";
  std::string branch;
  bool no_reach_back = false;
  bool json = false;
};

std::string Fixed(double v, int decimals) { return common::FormatFixed(v, decimals); }

void Run(const IkFlags& flags, bool pitch_given, int& exit_code) {
  const ArmSource source =
      LoadArmSource("ik", flags.arm_file, flags.calibration_file, flags.frame);
  const arm::ArmModel& arm = source.arm;
  const std::optional<common::RigidTransform>& X_CB = source.X_CB;
  for (const double v : flags.target_mm) {
    if (!std::isfinite(v)) throw std::invalid_argument("ik: --target-mm: expected finite numbers");
  }
  if (!std::isfinite(flags.pitch_deg)) {
    throw std::invalid_argument("ik: --pitch-deg: expected a finite number");
  }
  const common::Vector3 p_target(common::MmToM(flags.target_mm[0]),
                                 common::MmToM(flags.target_mm[1]),
                                 common::MmToM(flags.target_mm[2]));
  const common::Vector3 p_BE = flags.frame == "camera" ? X_CB->inverse() * p_target : p_target;

  arm::IkOptions options;
  if (!flags.branch.empty()) {
    options.branch = flags.branch == "elbow_up" ? arm::ElbowBranch::kUp : arm::ElbowBranch::kDown;
  }
  options.allow_reach_back = !flags.no_reach_back;

  arm::IkResult result;
  double pitch_deg = flags.pitch_deg;
  std::string pitch_note = "given";
  if (pitch_given) {
    result = arm::SolveIk(arm, p_BE, DegToRad(pitch_deg), options);
  } else {
    pitch_note = "chosen: the first of -90..90° in 5° steps that is reachable";
    for (double p = kFirstPitchDeg; p <= kLastPitchDeg + 1e-9; p += kPitchStepDeg) {
      result = arm::SolveIk(arm, p_BE, DegToRad(p), options);
      pitch_deg = p;
      if (result.reachable) break;
    }
    if (!result.reachable) {
      // Say why at the pitch that reaches furthest towards the target: along the line from
      // the shoulder to it.
      const double r = std::hypot(p_BE.x(), p_BE.y());
      double along = RadToDeg(std::atan2(p_BE.z(), r));
      along = std::round(std::clamp(along, kFirstPitchDeg, kLastPitchDeg) * 10) / 10;
      const arm::IkResult at = arm::SolveIk(arm, p_BE, DegToRad(along), options);
      result.reason = "no gripper pitch from -90° to 90° (5° steps) reaches the target; " +
                      (at.reachable ? result.reason : at.reason);
    }
  }

  if (flags.json) {
    Json out = Json::MakeObject();
    out.Set("reachable", result.reachable);
    if (result.reachable) {
      const arm::IkSolution& s = *result.solution;
      const double angles[4] = {s.angles.base, s.angles.shoulder, s.angles.elbow, s.angles.wrist};
      Json joints = Json::MakeObject(), pulses = Json::MakeObject();
      for (int i = 0; i < arm::kKinematicJointCount; ++i) {
        const std::string name(arm::JointName(static_cast<arm::Joint>(i)));
        joints.Set(name, RadToDeg(angles[i]));
        pulses.Set(name, (*s.pulses)[i]);
      }
      out.Set("joints_deg", joints);
      out.Set("pulse_us", pulses);
      out.Set("branch", s.branch == arm::ElbowBranch::kUp ? "elbow_up" : "elbow_down");
      out.Set("reason", nullptr);
    } else {
      out.Set("joints_deg", nullptr);
      out.Set("pulse_us", nullptr);
      out.Set("branch", nullptr);
      out.Set("reason", result.reason);
    }
    std::cout << out.Dump(2) << "\n";
  } else {
    std::cout << "target: " << Fixed(flags.target_mm[0], 3) << " " << Fixed(flags.target_mm[1], 3)
              << " " << Fixed(flags.target_mm[2], 3) << " mm in " << flags.frame << " frame";
    if (flags.frame == "camera") {
      std::cout << " (" << Fixed(common::MToMm(p_BE.x()), 3) << " "
                << Fixed(common::MToMm(p_BE.y()), 3) << " " << Fixed(common::MToMm(p_BE.z()), 3)
                << " mm in base frame)";
    }
    std::cout << "\n";
    if (!result.note.empty()) std::cout << "note: " << result.note << "\n";
    if (!result.reachable) {
      std::cout << "unreachable: " << result.reason << "\n";
    } else {
      const arm::IkSolution& s = *result.solution;
      std::cout << "pitch: " << Fixed(pitch_deg, 3) << "° (" << pitch_note << ")\n";
      std::cout << "branch: " << (s.branch == arm::ElbowBranch::kUp ? "elbow_up" : "elbow_down")
                << (s.reach_back ? " (reach-back: base turned 180°, leaning over the top)" : "")
                << "\n";
      const double angles[4] = {s.angles.base, s.angles.shoulder, s.angles.elbow, s.angles.wrist};
      std::cout << "joint     angle_deg      pulse_us  channel\n";
      for (int i = 0; i < arm::kKinematicJointCount; ++i) {
        const auto j = static_cast<arm::Joint>(i);
        char line[128];
        std::snprintf(line, sizeof line, "%-8s %11.6f %13.6f  %d\n",
                      std::string(arm::JointName(j)).c_str(), RadToDeg(angles[i]), (*s.pulses)[i],
                      arm.servo(j).channel);
        std::cout << line;
      }
    }
  }
  exit_code = result.reachable ? kExitOk : kExitNoAnswer;
}

}  // namespace

void AddIkCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<IkFlags>();
  CLI::App* sub = app.add_subcommand(
      "ik",
      "Inverse kinematics: joint angles and pulse widths putting the tool centre point at "
      "a target (exit 3 when unreachable)");
  AddArmSourceOptions(sub, flags->arm_file, flags->calibration_file);
  sub->add_option("--target-mm", flags->target_mm, "Tool centre point target X Y Z, mm")
      ->expected(3)
      ->required();
  auto* pitch_opt = sub->add_option(
      "--pitch-deg", flags->pitch_deg,
      "Gripper pitch above the base's xy plane, deg (0: horizontal pointing away from the base "
      "axis, -90: down); default: the first reachable of -90, -85, ..., 90")
      ->check(CLI::Range(-180.0, 180.0));
  sub->add_option("--frame", flags->frame, "Frame of --target-mm: base or camera")
      ->check(CLI::IsMember({"base", "camera"}));
  sub->add_option("--branch", flags->branch,
                  "Preferred elbow branch (default: the arm model's preferred_branch)")
      ->check(CLI::IsMember({"elbow_up", "elbow_down"}));
  sub->add_flag("--no-reach-back", flags->no_reach_back,
                "Do not consider turning the base 180° and reaching over the top");
  sub->add_flag("--json", flags->json, "Print JSON");
  sub->callback([flags, pitch_opt, &exit_code] { Run(*flags, pitch_opt->count() > 0, exit_code); });
}

}  // namespace tofarm::apps
