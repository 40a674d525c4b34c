#pragma once
/// The arm model shared by the simulator, the calibration and the controller: a
/// base yaw joint and three pitch joints (shoulder, elbow, wrist) in one arm plane,
/// plus the gripper; link lengths; where the retro-reflective targets sit; and
/// per servo the channel, pulse limits, joint limits and the linear map
///   angle_deg = offset_deg + gain_deg_per_us · (pulse_us − 1500).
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

/// One servo's channel, limits and pulse-width map.
struct ServoMap {
  int channel = 0;
  double gain_deg_per_us = 0.09;
  double offset_deg = 0;  ///< joint angle at 1500 µs
  double min_us = 500;
  double max_us = 2500;
  double min_angle_deg = -180;  ///< joint limits (the arm's, beyond the pulse limits)
  double max_angle_deg = 180;

  /// Joint angle (deg) for a pulse width (µs), by the linear map.
  double AngleDeg(double pulse_us) const { return offset_deg + gain_deg_per_us * (pulse_us - 1500.0); }
  /// Pulse width (µs) for a joint angle (deg), by the inverse map (no limit check).
  double PulseUs(double angle_deg) const { return 1500.0 + (angle_deg - offset_deg) / gain_deg_per_us; }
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

  const ServoMap& servo(Joint j) const { return servos[static_cast<int>(j)]; }
  ServoMap& servo(Joint j) { return servos[static_cast<int>(j)]; }
};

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

/// Parses "base=1500,shoulder=1400,..." (the CLI's --pose/--pulse value) into pulse widths
/// indexed by Joint, starting from `defaults` (joints not named keep their default). Throws
/// std::invalid_argument naming the bad item (unknown joint, repeated joint, not a number).
std::array<double, kJointCount> ParsePulseAssignments(const std::string& text,
                                                      const std::array<double, kJointCount>& defaults);

}  // namespace tofarm::arm
