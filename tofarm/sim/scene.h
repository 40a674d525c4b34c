#pragma once
/// The simulated scene: camera placement and sensor, the arm and its servos, the table, the
/// wall and free objects, read from a scene YAML file (schema in docs/scene.md) or from the
/// embedded default scene, which is the paper's set-up.
///
/// Frames: W is the world frame (origin on the table top, z up), B the arm base (origin where
/// the base axis meets the shoulder axis, z along the base axis), C the camera (x right,
/// y down, z forward). Lengths are metres and angles radians unless a name carries a unit
/// suffix; the file's keys are in millimetres and degrees.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/arm_shape.h"
#include "tofarm/common/geometry.h"
#include "tofarm/common/yaml.h"
#include "tofarm/sim/ray_caster.h"
#include "tofarm/sim/sensor_config.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::sim {

/// Builds the camera pose X_WC from a position, a look-at point and an up direction (all in
/// W): z_C = normalize(look_at − position), x_C = normalize(z_C × up), y_C = z_C × x_C, then
/// the frame is rotated by `roll` (rad) about z_C. Throws std::invalid_argument when the
/// look-at point equals the position or `up` is parallel to the view direction.
common::RigidTransform CameraPoseFromLookAt(const common::Vector3& position_W,
                                            const common::Vector3& look_at_W,
                                            const common::Vector3& up_W, double roll);

/// The most sub-rays one simulated frame may cast (width_px × height_px × supersampling²); a
/// scene's camera over it is refused when the scene is read. 2^24: 1024 × 1024 pixels at 4 × 4
/// supersampling, 41 times the SR4000's default frame (176 × 144 at 4 × 4); `simulate` of one
/// such frame peaked at 0.76 GB resident (2026-12-16).
inline constexpr long long kMaxRaysPerFrame = 1LL << 24;

/// Where the camera is and what it is.
struct SceneCamera {
  tof::CameraConfig model = tof::Sr4000Config();  ///< geometry and processing settings
  /// The ToF sensor simulator's settings. A scene's default integration time is the paper's
  /// low one (kPaperLowIntegrationTimeMs), not SensorConfig's 30 frames/s default.
  SensorConfig sensor = [] {
    SensorConfig c;
    c.integration_time_ms = kPaperLowIntegrationTimeMs;
    return c;
  }();
  common::Vector3 position_W{0.100, 0.880, 0.250};
  common::Vector3 look_at_W{0.120, 0.0, 0.150};
  common::Vector3 up_W{0, 0, 1};
  double roll = 0;  ///< rad, about z_C

  /// The camera's pose in W (CameraPoseFromLookAt).
  common::RigidTransform X_WC() const {
    return CameraPoseFromLookAt(position_W, look_at_W, up_W, roll);
  }
};

/// The simulator-only properties of one servo (its pulse map is in the arm model).
struct ServoDynamics {
  /// Width of the band of pulse widths, µs, centred on where the servo stands, inside which
  /// a new target does not move it.
  double deadband_us = 4;
  /// Play between the motor and the output shaft, deg: at rest the output lags the motor by
  /// half of it on the side of the last motion.
  double backlash_deg = 0.3;
  /// Largest angular speed, deg/s.
  double speed_deg_per_s = 250;
  /// Droop under gravity, deg per N·m of gravity torque about the joint (pitch joints only);
  /// nullopt: a stiff servo that always reaches its target.
  std::optional<double> compliance_deg_per_n_m;
};

/// The AL5D's standard gripper: two fingers on slides, geared together, driven by the gripper
/// servo. The servo's output angle maps back through its true map to a pulse width, and the
/// pulse to the distance between the finger pads linearly from `closed_us` (0) to `open_us`
/// (max_opening), clamped to [0, max_opening].
struct SceneGripper {
  double open_us = 2500;
  double closed_us = 500;
  double max_opening = 0.03175;  ///< m, fully open (the public AL5D URDFs: 1.25 in)
  double max_force = 5;          ///< N, the most each finger pushes with (actuator forcerange)

  /// Distance between the pads for a pulse width, m.
  double Opening(double pulse_us) const;
};

/// The arm as placed in the scene.
struct SceneArm {
  bool present = true;
  arm::ArmModel model = arm::Al5dPreset();  ///< geometry and the TRUE pulse-width maps
  common::Vector3 base_position_W{0, 0, 0.070};
  double base_yaw = 0;  ///< rad, rotation of B about W's z axis
  std::array<ServoDynamics, arm::kJointCount> dynamics;
  /// Pulse widths the servos stand at when the simulation starts, µs, indexed by Joint.
  std::array<double, arm::kJointCount> initial_pulses_us{1500, 1500, 1500, 1500, 1500};
  /// Albedo of the dark paper covering the arm.
  double reflectivity = 0.08;
  /// Retro-reflective gain of the target discs relative to a white Lambertian surface (the
  /// paper's black 3M Scotchlite 680 sheeting: kBlackSheetingGain, docs/tof_model.md).
  double target_gain = kBlackSheetingGain;
  /// false: the arm carries no target discs (the markerless calibration's arm).
  bool discs = true;
  /// The links' solids: today's boxes or the AL5D's parts (arm::Al5dShape).
  arm::ShapeKind shape = arm::ShapeKind::kBoxes;
  SceneGripper gripper;

  /// The base frame's pose in W: a translation to base_position_W and a yaw about z.
  common::RigidTransform X_WB() const;
  /// Distance between the finger pads (m) at the gripper servo's output angle (rad).
  double GripperOpening(double gripper_angle) const;
};

/// A free object on the table or in the air.
struct SceneObject {
  enum class Shape { kCylinder, kBox, kSphere };
  std::string name;  ///< "object_<index>" unless the file gives `name`
  Shape shape = Shape::kBox;
  /// Cylinder: (diameter, length, 0); box: full edge lengths along its local x, y, z;
  /// sphere: (diameter, 0, 0). Metres.
  common::Vector3 size{0.05, 0.05, 0.05};
  common::Vector3 position_W{0, 0, 0.025};  ///< centre
  /// Orientation: a cylinder's axis and a box's local z axis are R_WO's third column.
  common::Matrix3 R_WO = common::Matrix3::Identity();
  Material material;
  /// false: fixed in W (the scene's default); true: a free body that falls, rests, is
  /// pushed and held (the physical cell, physical_cell.h).
  bool dynamic = false;
  double mass = 0.05;     ///< kg (dynamic objects)
  double friction = 0.6;  ///< sliding friction coefficient of its contacts (dynamic objects)
  /// Vibration of a fixed object's mount (issue #19, docs/tof_model.md "Realism"): an
  /// Ornstein–Uhlenbeck displacement in W, independent per axis and per object, of
  /// stationary 1σ `vibration_um` (µm; 0: still, the default) and correlation time
  /// `vibration_correlation_time_s`, in simulated time. Ignored for dynamic objects.
  double vibration_um = 0;
  double vibration_correlation_time_s = 2;
};

/// The table: a slab whose top is W's z = 0 plane.
struct SceneTable {
  bool present = true;
  common::Vector2 center_W{0.100, 0.100};  ///< x, y of the top's centre
  common::Vector2 size{1.400, 1.000};      ///< along W's x and y
  double reflectivity = 0.3;
};

/// The wall: a vertical (or any) flat panel facing the scene.
struct SceneWall {
  bool present = true;
  common::Vector3 position_W{0.100, -0.400, 0.750};  ///< centre of the face
  common::Vector3 normal_W{0, 1, 0};                 ///< unit normal of the face
  common::Vector2 size{2.000, 1.500};                ///< width, height
  double reflectivity = 0.6;
};

/// The physical cell's settings (physical_cell.h).
struct ScenePhysics {
  double timestep = 0.001;  ///< s, MuJoCo's mj_step
  /// Skip stepping while the arm rests and nothing dynamic moves, and step only the end of a
  /// motion when the scene has no dynamic object (physical_cell.h); false: step everything.
  bool kinematic_at_rest = true;
};

struct Scene {
  /// Where it was read from, for messages: the file (LoadScene), else empty.
  std::string source;
  std::uint64_t seed = 1;
  ScenePhysics physics;
  SceneCamera camera;
  SceneArm arm;
  std::vector<SceneObject> objects;
  SceneTable table;
  SceneWall wall;
};

/// Why `name` cannot name a scene object, or empty when it can: 1–64 characters of
/// A–Z a–z 0–9 _ . - starting with a letter, and not a name the world's own bodies use
/// (table, wall, tof, the arm's parts: anything starting with "target_", "finger", "servo_").
/// The names go into the MJCF the simulator builds, so nothing else is allowed (issue #15).
std::string ObjectNameProblem(const std::string& name);

/// The embedded default scene's YAML text (the paper's set-up; docs/scene.md).
const std::string& DefaultSceneYaml();
/// The default scene: DefaultSceneYaml() parsed by ReadScene.
Scene DefaultScene();
/// Reads a scene from a parsed YAML document and rejects unknown keys. Every key has a
/// default. Throws std::invalid_argument naming the key (and the allowed range) on a wrong
/// type, an out-of-range value or an unknown key.
Scene ReadScene(const common::YamlNode& root);
/// Loads a scene file (ReadScene). Throws std::runtime_error when it cannot be read.
Scene LoadScene(const std::filesystem::path& path);

}  // namespace tofarm::sim
