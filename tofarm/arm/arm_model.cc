#include "tofarm/arm/arm_model.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <system_error>

#include "tofarm/common/units.h"

namespace tofarm::arm {
namespace {

using common::MmToM;
using common::MToMm;
using common::Range;
using common::YamlNode;

constexpr std::array<std::string_view, kJointCount> kJointNames = {"base", "shoulder", "elbow",
                                                                   "wrist", "gripper"};

// The SSC-32 drives channels 0–31 and executes pulses of 500–2500 µs.
constexpr Range kChannelRange{0, 31};
constexpr Range kPulseRange{kBoardMinPulseUs, kBoardMaxPulseUs};
constexpr Range kAngleRange{-360, 360};
constexpr Range kGainRange{-1, 1};
constexpr double kMinAbsGainDegPerUs = 0.01;

constexpr std::array<std::string_view, kTargetCount> kTargetNames = {"shoulder", "elbow", "wrist",
                                                                     "tool"};

}  // namespace

ServoMap ReadServoMap(const YamlNode& node, const ServoMap& defaults) {
  ServoMap s = defaults;
  s.channel = node.Integer("channel", defaults.channel, kChannelRange);
  s.gain_deg_per_us = node.Number("gain_deg_per_us", defaults.gain_deg_per_us, kGainRange);
  if (std::abs(s.gain_deg_per_us) < kMinAbsGainDegPerUs) {
    node.Fail("gain_deg_per_us", "gain " + std::to_string(s.gain_deg_per_us) +
                                     " deg/µs is too small; |gain| must be at least 0.01 deg/µs");
  }
  s.offset_deg = node.Number("offset_deg", defaults.offset_deg, kAngleRange);
  s.min_us = node.Number("min_us", defaults.min_us, kPulseRange);
  s.max_us = node.Number("max_us", defaults.max_us, kPulseRange);
  if (!(s.min_us < s.max_us)) {
    node.Fail("max_us", "max_us (" + std::to_string(s.max_us) + ") must be above min_us (" +
                            std::to_string(s.min_us) + ")");
  }
  s.min_angle_deg = node.Number("min_angle_deg", defaults.min_angle_deg, kAngleRange);
  s.max_angle_deg = node.Number("max_angle_deg", defaults.max_angle_deg, kAngleRange);
  if (!(s.min_angle_deg < s.max_angle_deg)) {
    node.Fail("max_angle_deg", "max_angle_deg (" + std::to_string(s.max_angle_deg) +
                                   ") must be above min_angle_deg (" +
                                   std::to_string(s.min_angle_deg) + ")");
  }
  if (s.max_angle_deg - s.min_angle_deg > 360.0) {
    node.Fail("max_angle_deg",
              "the joint range [min_angle_deg, max_angle_deg] spans more than 360°");
  }
  return s;
}

void CheckDistinctChannels(const YamlNode& servos_node, const std::array<ServoMap, kJointCount>& servos) {
  for (int i = 0; i < kJointCount; ++i) {
    for (int k = 0; k < i; ++k) {
      if (servos[i].channel == servos[k].channel) {
        servos_node.Map(std::string(kJointNames[i]))
            .Fail("channel", "channel " + std::to_string(servos[i].channel) +
                                 " is already used by servos." + std::string(kJointNames[k]));
      }
    }
  }
}

void ReadWorkspace(const YamlNode& node, Workspace& workspace) {
  const YamlNode w = node.Map("workspace");
  auto read = [&](const char* key, std::optional<double>& value) {
    if (w.IsNull(key)) {
      w.Ignore(key);
      value = std::nullopt;
    } else if (w.Has(key)) {
      value = MmToM(w.RequiredNumber(key, Range{-1e4, 1e4}));
    }
  };
  read("table_below_base_mm", workspace.table_below_base);
  read("behind_base_mm", workspace.behind_base);
}

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string JointList() {
  std::string out;
  for (const auto name : kJointNames) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

}  // namespace

namespace {

// The name of enum value `e` in `names`, and the value named `name`.
template <typename Enum, std::size_t N>
std::string_view NameOf(Enum e, const std::array<std::string_view, N>& names) {
  const std::size_t i = static_cast<std::size_t>(e);
  return i < N ? names[i] : std::string_view("unknown");
}
template <typename Enum, std::size_t N>
std::optional<Enum> FromName(std::string_view name, const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) return static_cast<Enum>(i);
  }
  return std::nullopt;
}

}  // namespace

std::string_view TargetName(Target target) { return NameOf(target, kTargetNames); }
std::optional<Target> TargetFromName(std::string_view name) { return FromName<Target>(name, kTargetNames); }

std::array<double, kJointCount> NeutralPulses() {
  std::array<double, kJointCount> p;
  p.fill(kNeutralPulseUs);
  return p;
}

std::string_view JointName(Joint joint) { return NameOf(joint, kJointNames); }
std::optional<Joint> JointFromName(std::string_view name) { return FromName<Joint>(name, kJointNames); }

ArmModel Al5dPreset() {
  ArmModel arm;
  arm.name = "al5d";
  arm.geometry = ArmGeometry{};  // the paper's 146.5 / 186.5 / 100 mm, targets at 44 mm
  arm.preferred_branch = ElbowBranch::kUp;
  // Nominal maps: 0.09 deg/µs, so 500–2500 µs spans ±90° about the angle at 1500 µs.
  // Joint limits: the nominal pulse span, except the elbow, which cannot fold the
  // forearm back onto the upper arm (−180°): it stops at −165°.
  struct Nominal {
    double offset_deg, min_angle_deg, max_angle_deg;
  };
  constexpr std::array<Nominal, kJointCount> kNominal = {{
      {0, -90, 90},    // base: yaw of the arm plane
      {90, 0, 180},    // shoulder: upper arm vertical at 1500 µs
      {-90, -165, 0},  // elbow: forearm horizontal (with the shoulder at 90°)
      {0, -90, 90},    // wrist: gripper along the forearm
      {0, -90, 90},    // gripper
  }};
  for (int i = 0; i < kJointCount; ++i) {
    ServoMap& s = arm.servos[i];
    s.channel = i;
    s.gain_deg_per_us = 0.09;
    s.offset_deg = kNominal[i].offset_deg;
    s.min_us = 500;
    s.max_us = 2500;
    s.min_angle_deg = kNominal[i].min_angle_deg;
    s.max_angle_deg = kNominal[i].max_angle_deg;
  }
  return arm;
}

/// Lengths of a hobby arm, mm: above 0 and at most 10 m (a 1e308 link made MuJoCo fail).
constexpr common::Range kLengthRangeMm{0, 10000, true};

ArmModel ReadArmModel(const YamlNode& node) {
  const std::string preset = node.String("preset", "al5d", {"al5d"});
  ArmModel arm = Al5dPreset();
  arm.name = preset;

  const YamlNode links = node.Map("links_mm");
  ArmGeometry& g = arm.geometry;
  g.shoulder_elbow = MmToM(links.Number("shoulder_elbow", MToMm(g.shoulder_elbow), kLengthRangeMm));
  g.elbow_wrist = MmToM(links.Number("elbow_wrist", MToMm(g.elbow_wrist), kLengthRangeMm));
  g.wrist_tool = MmToM(links.Number("wrist_tool", MToMm(g.wrist_tool), kLengthRangeMm));
  g.target_offset =
      MmToM(node.Number("target_offset_mm", MToMm(g.target_offset), {0, 10000}));
  g.target_diameter = MmToM(node.Number("target_diameter_mm", MToMm(g.target_diameter), kLengthRangeMm));
  if (node.IsNull("tool_target_mm")) {
    node.OptionalNumber("tool_target_mm");  // marks the key as read
    g.tool_target = std::nullopt;
  } else if (node.Has("tool_target_mm")) {
    g.tool_target = MmToM(node.RequiredNumber("tool_target_mm", kLengthRangeMm));
  }

  const std::string branch = node.String(
      "preferred_branch", arm.preferred_branch == ElbowBranch::kUp ? "elbow_up" : "elbow_down",
      {"elbow_up", "elbow_down"});
  arm.preferred_branch = branch == "elbow_up" ? ElbowBranch::kUp : ElbowBranch::kDown;

  const YamlNode servos = node.Map("servos");
  for (const Joint j : kAllJoints) {
    const std::string name(JointName(j));
    arm.servo(j) = ReadServoMap(servos.Map(name), arm.servo(j));
  }
  CheckDistinctChannels(servos, arm.servos);
  ReadWorkspace(node, arm.workspace);
  return arm;
}

ArmModel LoadArmModel(const std::filesystem::path& path) {
  const YamlNode root = YamlNode::LoadFile(path);
  ArmModel arm = ReadArmModel(root);
  root.CheckAllKeysUsed();
  return arm;
}

std::array<double, kJointCount> ParsePulseAssignments(
    const std::string& text, const std::array<double, kJointCount>& defaults) {
  std::array<double, kJointCount> out = defaults;
  std::array<bool, kJointCount> seen{};
  const std::string_view all = text;
  if (Trim(all).empty()) {
    throw std::invalid_argument(
        "pulse assignments: empty; expected joint=US items such as "
        "'base=1500,shoulder=1400'");
  }
  std::size_t start = 0;
  while (start <= all.size()) {
    const std::size_t comma = all.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? all.size() : comma;
    const std::string_view item = Trim(all.substr(start, end - start));
    const std::string quoted = "pulse assignment '" + std::string(item) + "'";
    if (item.empty()) {
      throw std::invalid_argument("pulse assignments '" + text +
                                  "': empty item; expected joint=US items separated by commas");
    }
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      throw std::invalid_argument(quoted + ": expected joint=US (e.g. shoulder=1400)");
    }
    const std::string_view name = Trim(item.substr(0, eq));
    const std::string_view value = Trim(item.substr(eq + 1));
    const auto joint = JointFromName(name);
    if (!joint) {
      throw std::invalid_argument(quoted + ": unknown joint '" + std::string(name) +
                                  "'; expected one of " + JointList());
    }
    const int i = static_cast<int>(*joint);
    if (seen[i]) {
      throw std::invalid_argument(quoted + ": joint '" + std::string(name) +
                                  "' is assigned more than once");
    }
    seen[i] = true;
    double us = 0;
    const char* first = value.data();
    const char* last = value.data() + value.size();
    if (!value.empty() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, us);
    if (value.empty() || ec != std::errc() || ptr != last || !std::isfinite(us)) {
      throw std::invalid_argument(quoted + ": '" + std::string(value) +
                                  "' is not a pulse width in µs (a finite number)");
    }
    out[i] = us;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace tofarm::arm
