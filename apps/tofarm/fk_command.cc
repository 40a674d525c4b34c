// tofarm fk: the tool centre point and every target for given pulse widths.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "apps/tofarm/arm_source.h"
#include "apps/tofarm/commands.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/arm/pulse_check.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"
#include "tofarm/common/units.h"

namespace tofarm::apps {
namespace {

using common::Json;
using common::MToMm;
using common::RadToDeg;
using common::Vector3;

struct FkFlags {
  std::string arm_file;
  std::string calibration_file;
  std::string pulse;
  std::string frame = "base";
  bool json = false;
};

std::string Deg(double angle) { return common::FormatFixed(RadToDeg(angle), 6); }

Json PointMm(const Vector3& p) {
  return Json(Json::Array{MToMm(p.x()), MToMm(p.y()), MToMm(p.z())});
}

std::string FormatPoint(const Vector3& p) {
  return common::FormatFixed(MToMm(p.x()), 6, 12) + " " + common::FormatFixed(MToMm(p.y()), 6, 12) +
         " " + common::FormatFixed(MToMm(p.z()), 6, 12);
}

void Run(const FkFlags& flags, int& exit_code) {
  const ArmSource source =
      LoadArmSource("fk", flags.arm_file, flags.calibration_file, flags.frame);
  const arm::ArmModel& arm = source.arm;
  const std::optional<common::RigidTransform>& X_CB = source.X_CB;

  // Joints not named stay at 1500 µs.
  arm::PulseWidths pulses;
  try {
    pulses = arm::ParsePulseAssignments(flags.pulse, arm::NeutralPulses());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("fk: --pulse: ") + e.what());
  }
  // Reject (never clamp) pulse widths outside a servo's range and angles outside its limits.
  if (const auto why = arm::PulseWidthsViolation(arm, pulses)) {
    throw std::invalid_argument("fk: --pulse: " + *why);
  }
  const arm::JointAngles q = arm::AnglesFromPulses(arm, pulses);
  const arm::ArmPoints p_B = arm::ForwardKinematics(arm.geometry, q);
  const arm::ArmPoints p = flags.frame == "camera" ? arm::TransformPoints(*X_CB, p_B) : p_B;

  if (flags.json) {
    Json out = Json::MakeObject();
    out.Set("frame", flags.frame);
    out.Set("tcp_mm", PointMm(p.tcp));
    Json targets = Json::MakeObject();
    targets.Set("shoulder", PointMm(p.shoulder_target));
    targets.Set("elbow", PointMm(p.elbow_target));
    targets.Set("wrist", PointMm(p.wrist_target));
    targets.Set("tool", p.tool_target ? PointMm(*p.tool_target) : Json(nullptr));
    out.Set("targets_mm", targets);
    std::cout << out.Dump(2) << "\n";
  } else {
    std::cout << "joints (deg): base " << Deg(q.base) << ", shoulder " << Deg(q.shoulder)
              << ", elbow " << Deg(q.elbow) << ", wrist " << Deg(q.wrist) << "; gripper pitch "
              << Deg(arm::IkPitch(arm.geometry, q)) << " (as ik --pitch-deg takes it)\n";
    std::cout << "points in " << flags.frame << " frame, mm:        x            y            z\n";
    std::cout << "tool centre point    " << FormatPoint(p.tcp) << "\n";
    std::cout << "shoulder joint       " << FormatPoint(p.shoulder) << "\n";
    std::cout << "elbow joint          " << FormatPoint(p.elbow) << "\n";
    std::cout << "wrist joint          " << FormatPoint(p.wrist) << "\n";
    std::cout << "shoulder target      " << FormatPoint(p.shoulder_target) << "\n";
    std::cout << "elbow target         " << FormatPoint(p.elbow_target) << "\n";
    std::cout << "wrist target         " << FormatPoint(p.wrist_target) << "\n";
    if (p.tool_target) std::cout << "tool target          " << FormatPoint(*p.tool_target) << "\n";
  }
  exit_code = kExitOk;
}

}  // namespace

void AddFkCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<FkFlags>();
  CLI::App* sub = app.add_subcommand(
      "fk", "Forward kinematics: the tool centre point and every target for given pulse widths");
  AddArmSourceOptions(sub, flags->arm_file, flags->calibration_file);
  sub->add_option("--pulse", flags->pulse,
                  "Pulse widths, e.g. base=1500,shoulder=1400,elbow=1600,wrist=1500 (µs; joints "
                  "not named stay at 1500)")
      ->required();
  sub->add_option("--frame", flags->frame, "Frame of the printed points: base or camera")
      ->check(CLI::IsMember({"base", "camera"}));
  sub->add_flag("--json", flags->json, "Print JSON");
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
