#pragma once
/// The arm model shared by the simulator, the calibration and the controller: a
/// base yaw joint and three pitch joints (shoulder, elbow, wrist) in one arm plane,
/// plus the gripper; link lengths; where the retro-reflective targets sit; and
/// per servo the channel, pulse limits, joint limits and the linear map
///   angle_deg = offset_deg + gain_deg_per_us · (pulse_us − kNeutralPulseUs).
///
/// Joint conventions (docs/notation.md): base = yaw of the arm plane about B's z
/// axis from B's x axis; shoulder = elevation of shoulder→elbow above B's xy plane;
/// elbow = angle of elbow→wrist relative to shoulder→elbow; wrist = angle of the
/// gripper relative to elbow→wrist. The gripper's pitch above B's xy plane is
/// shoulder + elbow + wrist. B's origin is where the base axis meets the shoulder axis.
///
/// Lengths are metres, angles radians, except where a name carries a unit suffix.

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "tofarm/common/yaml.h"

namespace tofarm::arm {

/// The arm's servos, in the order of the SSC-32's default AL5D wiring.
enum class Joint { kBase = 0, kShoulder = 1, kElbow = 2, kWrist = 3, kGripper = 4 };
inline constexpr int kJointCount = 5;
/// The four joints that position the tool (all but the gripper).
inline constexpr int kKinematicJointCount = 4;
inline constexpr std::array<Joint, kJointCount> kAllJoints = {
    Joint::kBase, Joint::kShoulder, Joint::kElbow, Joint::kWrist, Joint::kGripper};

/// "base", "shoulder", "elbow", "wrist", "gripper".
std::string_view JointName(Joint joint);
/// Parses a joint name; nullopt when unknown.
std::optional<Joint> JointFromName(std::string_view name);

/// The arm's retro-reflective targets, one identity for the target finder, the calibration
/// and the simulator: the discs on the shoulder, elbow and wrist axes and the optional fourth
/// on the gripper (the tool target). The values index every per-target array.
enum class Target { kShoulder = 0, kElbow = 1, kWrist = 2, kTool = 3 };
inline constexpr int kTargetCount = 4;
inline constexpr std::array<Target, kTargetCount> kAllTargets = {Target::kShoulder, Target::kElbow,
                                                                 Target::kWrist, Target::kTool};
/// "shoulder", "elbow", "wrist", "tool".
std::string_view TargetName(Target target);
/// Parses a target name; nullopt when unknown.
std::optional<Target> TargetFromName(std::string_view name);

/// The pulse width at which a servo map's offset is given (the centre of the SSC-32's
/// 500–2500 µs), µs.
inline constexpr double kNeutralPulseUs = 1500.0;
/// The SSC-32's pulse range, µs: every servo limit lies inside it.
inline constexpr double kBoardMinPulseUs = 500.0;
inline constexpr double kBoardMaxPulseUs = 2500.0;

/// The linear servo map, templated on the scalar so that the calibration's residuals (Ceres
/// Jets) and the product use one formula: angle_deg = offset_deg + gain · (pulse_us − 1500).
template <typename T>
T ServoAngleDeg(const T& gain_deg_per_us, const T& offset_deg, double pulse_us) {
  return offset_deg + gain_deg_per_us * (pulse_us - kNeutralPulseUs);
}

/// One servo's channel, limits and pulse-width map.
struct ServoMap {
  int channel = 0;
  double gain_deg_per_us = 0.09;
  double offset_deg = 0;  ///< joint angle at kNeutralPulseUs
  double min_us = 500;
  double max_us = 2500;
  double min_angle_deg = -180;  ///< joint limits (the arm's, beyond the pulse limits)
  double max_angle_deg = 180;

  /// Joint angle (deg) for a pulse width (µs), by the linear map.
  double AngleDeg(double pulse_us) const { return ServoAngleDeg(gain_deg_per_us, offset_deg, pulse_us); }
  /// Pulse width (µs) for a joint angle (deg), by the inverse map (no limit check).
  double PulseUs(double angle_deg) const { return kNeutralPulseUs + (angle_deg - offset_deg) / gain_deg_per_us; }
};

/// Where the arm may take its tool, in B. The joint commander (control::JointCommander)
/// refuses every pose whose tool centre point or wrist leaves it. Metres.
struct Workspace {
  /// Height of B's origin above the plane the arm stands on (the table): tool centre point
  /// and wrist must stay above z_B = −table_below_base. nullopt: no table check.
  std::optional<double> table_below_base = 0.070;
  /// How far behind the base axis the tool centre point and the wrist may go: x_B ≥
  /// −behind_base (B's x axis is the arm's direction at base angle 0). nullopt: no check.
  std::optional<double> behind_base = 0.150;
};

/// Fixed geometry, metres.
struct ArmGeometry {
  double shoulder_elbow = 0.1465;  ///< L1
  double elbow_wrist = 0.1865;     ///< L2
  double wrist_tool = 0.100;       ///< L3, wrist axis to the tool centre point
  /// Distance of the targets from the arm's centre plane, towards B's +y at zero base yaw.
  double target_offset = 0.044;
  double target_diameter = 0.028;
  /// Distance of the fourth (tool) target from the wrist axis along the gripper;
  /// nullopt: three targets, as in the paper.
  std::optional<double> tool_target = 0.060;
};

/// Which of the two elbow solutions IK prefers when both are within limits.
enum class ElbowBranch { kUp, kDown };

struct ArmModel {
  std::string name = "al5d";
  ArmGeometry geometry;
  std::array<ServoMap, kJointCount> servos;
  ElbowBranch preferred_branch = ElbowBranch::kUp;
  Workspace workspace;

  const ServoMap& servo(Joint j) const { return servos[static_cast<int>(j)]; }
  ServoMap& servo(Joint j) { return servos[static_cast<int>(j)]; }
};

/// Reads one servo block (channel, gain, offset, pulse and angle limits; docs/arm.md), keys
/// missing from `node` keeping `defaults`. The one reader of the block for the arm file, the
/// scene and the calibration file; keys it does not know are left for the caller. Throws
/// std::invalid_argument naming the document and key: a channel outside 0–31, pulse limits
/// outside the board's 500–2500 µs or not min_us < max_us, a gain below 0.01 deg/µs in size,
/// angle limits not increasing or spanning more than 360°, a number that is not finite.
ServoMap ReadServoMap(const common::YamlNode& node, const ServoMap& defaults);
/// Throws std::invalid_argument naming `servos_node`'s key when two joints share a channel.
void CheckDistinctChannels(const common::YamlNode& servos_node,
                           const std::array<ServoMap, kJointCount>& servos);
/// Reads the optional `workspace` block (table_below_base_mm, behind_base_mm: a length or
/// null to switch the check off) into `workspace`.
void ReadWorkspace(const common::YamlNode& node, Workspace& workspace);

/// The AL5D preset: links 146.5 / 186.5 / 100 mm, targets 44 mm from the centre plane and
/// a tool target 60 mm from the wrist; 0.09 deg/µs for every joint; at 1500 µs base 0°,
/// shoulder 90°, elbow −90°, wrist 0°; channels 0–4.
ArmModel Al5dPreset();

/// Reads the arm keys of a YAML map (docs/arm.md), starting from the preset named by
/// `preset`. Leaves keys it does not know unread so a caller (the scene) can read its own
/// extra keys; the caller runs CheckAllKeysUsed. Throws std::invalid_argument naming the key.
ArmModel ReadArmModel(const common::YamlNode& node);
/// Loads an arm YAML file, rejecting unknown keys.
ArmModel LoadArmModel(const std::filesystem::path& path);

/// The pulse widths of every joint at kNeutralPulseUs.
std::array<double, kJointCount> NeutralPulses();

/// Parses "base=1500,shoulder=1400,..." (the CLI's --pose/--pulse value) into pulse widths
/// indexed by Joint, starting from `defaults` (joints not named keep their default). Throws
/// std::invalid_argument naming the bad item (unknown joint, repeated joint, not a number).
std::array<double, kJointCount> ParsePulseAssignments(const std::string& text,
                                                      const std::array<double, kJointCount>& defaults);

}  // namespace tofarm::arm
