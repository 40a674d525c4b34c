#include "tofarm/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tofarm/common/number_format.h"
#include "tofarm/common/units.h"

namespace tofarm::sim {
namespace {

using common::DegToRad;
using common::kNonNegative;
using common::kPositive;
using common::Matrix3;
using common::MmToM;
using common::MToMm;
using common::Range;
using common::RigidTransform;
using common::Vector2;
using common::Vector3;
using common::YamlNode;

// Coordinates of anything in the scene, mm: a cube of ±20 m around W's origin.
constexpr Range kCoordinateRangeMm{-20000, 20000};
constexpr Range kSizeRangeMm{0, 20000, true};
constexpr Range kAlbedoRange{0, 1};
// Retro-reflective gain relative to a white Lambertian surface.
constexpr Range kGainRange{0, 10000, true};
constexpr Range kAngleRangeDeg{-360, 360};
constexpr Range kPulseRangeUs{500, 2500};
constexpr double kMaxSeed = 9007199254740992.0;  // 2^53: exactly representable

// The paper's set-up: an AL5D on a table, the SR4000 about 900 mm from the base looking at
// the arm's +y side (where the targets are), a wall behind the arm. Kept in step with the
// defaults in scene.h and the tables of docs/scene.md.
const char* const kDefaultSceneYaml =
    R"yaml(# tofarm default scene: the paper's set-up (docs/scene.md).
seed: 1
camera:
  preset: sr4000
  position_mm: [100, 880, 250]
  look_at_mm: [120, 0, 150]
  up: [0, 0, 1]
  roll_deg: 0
  # The paper's low integration time: the discs are the brightest objects, unsaturated.
  integration_time_ms: 0.5
arm:
  preset: al5d
  base_position_mm: [0, 0, 70]
  base_yaw_deg: 0
  links_mm: {shoulder_elbow: 146.5, elbow_wrist: 186.5, wrist_tool: 100}
  target_offset_mm: 44
  target_diameter_mm: 28
  tool_target_mm: 60
  reflectivity: 0.08
  target_gain: 3
  servos:
    base:     {channel: 0, gain_deg_per_us: 0.09, offset_deg: 0,   min_us: 500, max_us: 2500,
               initial_us: 1500, deadband_us: 4, backlash_deg: 0.3, speed_deg_per_s: 270}
    shoulder: {channel: 1, gain_deg_per_us: 0.09, offset_deg: 90,  min_us: 500, max_us: 2500,
               initial_us: 1500, deadband_us: 4, backlash_deg: 0.3, speed_deg_per_s: 300}
    elbow:    {channel: 2, gain_deg_per_us: 0.09, offset_deg: -90, min_us: 500, max_us: 2500,
               initial_us: 1500, deadband_us: 4, backlash_deg: 0.3, speed_deg_per_s: 210}
    wrist:    {channel: 3, gain_deg_per_us: 0.09, offset_deg: 0,   min_us: 500, max_us: 2500,
               initial_us: 1500, deadband_us: 4, backlash_deg: 0.3, speed_deg_per_s: 300}
    gripper:  {channel: 4, gain_deg_per_us: 0.09, offset_deg: 0,   min_us: 500, max_us: 2500,
               initial_us: 1500, deadband_us: 4, backlash_deg: 0.3, speed_deg_per_s: 280}
  # The standard gripper: pulse width -> distance between the finger pads.
  gripper: {open_us: 2500, closed_us: 500, max_opening_mm: 31.75, max_force_n: 5}
objects: []
physics:
  timestep_ms: 1
  kinematic_at_rest: true
table:
  present: true
  center_mm: [100, 100]
  size_mm: [1400, 1000]
  reflectivity: 0.3
wall:
  present: true
  position_mm: [100, -400, 750]
  normal: [0, 1, 0]
  size_mm: [2000, 1500]
  reflectivity: 0.6
)yaml";

// Default speeds, deg/s, of the AL5D's Hitec servos (HS-485HB base, HS-805BB shoulder,
// HS-755HB elbow, HS-645MG wrist, HS-422 gripper), rounded down from their no-load speeds
// for the arm's load.
constexpr std::array<double, arm::kJointCount> kDefaultSpeedDegPerS = {270, 300, 210, 300, 280};

Vector3 VectorMm(const YamlNode& node, const std::string& key, const Vector3& default_W) {
  return node.Vector(key, default_W * 1e3, kCoordinateRangeMm) * 1e-3;
}

Vector2 Pair(const YamlNode& node, const std::string& key, const Vector2& default_value,
             Range range) {
  const std::vector<double> v = node.Numbers(key, {default_value.x(), default_value.y()}, range);
  if (v.size() != 2) {
    node.Fail(key, "expected a list of 2 numbers, got " + std::to_string(v.size()));
  }
  return {v[0], v[1]};
}

Vector3 UnitDirection(const YamlNode& node, const std::string& key, const Vector3& default_value) {
  const Vector3 v = node.Vector(key, default_value, {-1e6, 1e6});
  if (!(v.norm() > 1e-9)) node.Fail(key, "expected a non-zero direction");
  return v.normalized();
}

SceneCamera ReadCamera(const YamlNode& c) {
  SceneCamera cam;
  cam.model = tof::ReadCameraConfig(c);
  const bool has_integration_time = c.Has("integration_time_ms");
  cam.sensor = ReadSensorConfig(c);
  // The simulator holds every sub-ray of a frame: refuse a frame it cannot hold (8192 × 8192
  // pixels at 16 × 16 supersampling are 1.7e10 rays) before anything is allocated.
  const double rays = static_cast<double>(cam.model.intrinsics.width) *
                      cam.model.intrinsics.height * cam.sensor.supersampling *
                      cam.sensor.supersampling;
  if (rays > static_cast<double>(kMaxRaysPerFrame)) {
    c.Fail("supersampling",
           std::to_string(cam.model.intrinsics.width) + " × " +
               std::to_string(cam.model.intrinsics.height) + " pixels at " +
               std::to_string(cam.sensor.supersampling) + " × " +
               std::to_string(cam.sensor.supersampling) + " supersampling are " +
               common::FormatFixed(rays, 0) + " rays a frame, over the simulator's budget of " +
               std::to_string(kMaxRaysPerFrame) +
               " (width_px × height_px × supersampling²: a frame at the budget needs about 0.8 GB)");
  }
  // A scene's default is the paper's low integration time, not the sensor's 30 frames/s one.
  if (!has_integration_time) cam.sensor.integration_time_ms = kPaperLowIntegrationTimeMs;
  cam.position_W = VectorMm(c, "position_mm", cam.position_W);
  cam.look_at_W = VectorMm(c, "look_at_mm", cam.look_at_W);
  cam.up_W = c.Vector("up", cam.up_W, {-1e6, 1e6});
  cam.roll = DegToRad(c.Number("roll_deg", 0, {-180, 180}));
  const Vector3 view = cam.look_at_W - cam.position_W;
  if (!(view.norm() > 1e-6)) {
    c.Fail("look_at_mm", "the look-at point must differ from position_mm");
  }
  if (!(cam.up_W.norm() > 1e-9) || view.normalized().cross(cam.up_W.normalized()).norm() < 1e-6) {
    c.Fail("up", "expected a non-zero direction not parallel to look_at_mm − position_mm");
  }
  return cam;
}

ServoDynamics ReadDynamics(const YamlNode& s, const ServoDynamics& defaults) {
  ServoDynamics d = defaults;
  d.deadband_us = s.Number("deadband_us", defaults.deadband_us, {0, 200});
  d.backlash_deg = s.Number("backlash_deg", defaults.backlash_deg, {0, 20});
  d.speed_deg_per_s = s.Number("speed_deg_per_s", defaults.speed_deg_per_s, {0, 10000, true});
  d.compliance_deg_per_n_m = s.OptionalNumber("compliance_deg_per_n_m", {0, 1000});
  return d;
}

SceneGripper ReadGripper(const YamlNode& arm) {
  SceneGripper g;
  const YamlNode n = arm.Map("gripper");
  g.open_us = n.Number("open_us", g.open_us, kPulseRangeUs);
  g.closed_us = n.Number("closed_us", g.closed_us, kPulseRangeUs);
  if (g.open_us == g.closed_us) n.Fail("open_us", "must differ from closed_us");
  g.max_opening = MmToM(n.Number("max_opening_mm", MToMm(g.max_opening), {0, 200, true}));
  g.max_force = n.Number("max_force_n", g.max_force, {0, 1000, true});
  return g;
}

SceneArm ReadArm(const YamlNode& root) {
  SceneArm a;
  if (root.IsNull("arm")) {
    root.Ignore("arm");
    a.present = false;
    return a;
  }
  const YamlNode node = root.Map("arm");
  a.present = node.Bool("present", true);
  if (!a.present) {
    // A scene without an arm: the remaining keys describe nothing; they are still read
    // so that a typo is reported, but the arm is not built.
    for (const auto& kv : node.raw()) {
      const std::string key = kv.first.as<std::string>();
      if (key != "present") node.Ignore(key);
    }
    return a;
  }
  a.model = arm::ReadArmModel(node);
  a.base_position_W = VectorMm(node, "base_position_mm", a.base_position_W);
  a.base_yaw = DegToRad(node.Number("base_yaw_deg", 0, {-180, 180}));
  a.reflectivity = node.Number("reflectivity", a.reflectivity, kAlbedoRange);
  a.target_gain = node.Number("target_gain", a.target_gain, kGainRange);
  a.discs = node.Bool("discs", a.discs);
  a.shape = node.String("shape", "boxes", {"boxes", "al5d"}) == "al5d" ? arm::ShapeKind::kAl5d
                                                                      : arm::ShapeKind::kBoxes;
  const YamlNode servos = node.Map("servos");
  for (const arm::Joint j : arm::kAllJoints) {
    const int i = static_cast<int>(j);
    const YamlNode s = servos.Map(std::string(arm::JointName(j)));
    ServoDynamics defaults;
    defaults.speed_deg_per_s = kDefaultSpeedDegPerS[i];
    a.dynamics[i] = ReadDynamics(s, defaults);
    const arm::ServoMap& map = a.model.servos[i];
    a.initial_pulses_us[i] = s.Number("initial_us", 1500, kPulseRangeUs);
    if (a.initial_pulses_us[i] < map.min_us || a.initial_pulses_us[i] > map.max_us) {
      s.Fail("initial_us", "value " + std::to_string(a.initial_pulses_us[i]) +
                               " is outside the servo's [min_us, max_us] = [" +
                               std::to_string(map.min_us) + ", " + std::to_string(map.max_us) +
                               "]");
    }
  }
  a.gripper = ReadGripper(node);
  return a;
}

}  // namespace

std::string ObjectNameProblem(const std::string& name) {
  if (name.empty() || name.size() > 64) return "an object name needs 1 to 64 characters";
  const auto letter = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); };
  if (!letter(name[0])) return "an object name starts with a letter (A-Z, a-z)";
  for (const char c : name) {
    if (!(letter(c) || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-')) {
      return "an object name may hold only A-Z a-z 0-9 _ . - (it goes into the simulator's MJCF)";
    }
  }
  for (const char* reserved : {"table", "wall", "tof", "tcp", "base", "shoulder", "elbow", "wrist", "gripper",
                               "turret", "upper_arm", "forearm", "hand", "palm"}) {
    if (name == reserved) return "\"" + name + "\" is the name of one of the world's own bodies";
  }
  for (const char* prefix : {"target_", "finger", "servo_", "base_", "shoulder_", "elbow_", "wrist_"}) {
    if (name.rfind(prefix, 0) == 0) return "names starting with \"" + std::string(prefix) + "\" are the arm's own";
  }
  return "";
}

namespace {

SceneObject ReadObject(const YamlNode& o, int index) {
  SceneObject obj;
  obj.name = o.String("name", "object_" + std::to_string(index));
  if (const std::string why = ObjectNameProblem(obj.name); !why.empty()) o.Fail("name", why);
  const std::string shape = o.String("shape", "box", {"cylinder", "box", "sphere"});
  std::vector<double> default_size_mm;
  std::size_t count = 3;
  if (shape == "cylinder") {
    obj.shape = SceneObject::Shape::kCylinder;
    default_size_mm = {50, 50};
    count = 2;
  } else if (shape == "sphere") {
    obj.shape = SceneObject::Shape::kSphere;
    default_size_mm = {50};
    count = 1;
  } else {
    obj.shape = SceneObject::Shape::kBox;
    default_size_mm = {50, 50, 50};
  }
  const std::vector<double> size_mm = o.Numbers("size_mm", default_size_mm, kSizeRangeMm);
  if (size_mm.size() != count) {
    const std::string what = count == 1   ? "[diameter]"
                             : count == 2 ? "[diameter, length]"
                                          : "[x, y, z]";
    o.Fail("size_mm", "a " + shape + " needs " + what + " (" + std::to_string(count) +
                          " numbers), got " + std::to_string(size_mm.size()));
  }
  obj.size = Vector3::Zero();
  for (std::size_t k = 0; k < count; ++k) obj.size[static_cast<int>(k)] = MmToM(size_mm[k]);
  obj.position_W = VectorMm(o, "position_mm", Vector3(0, 0, obj.size.maxCoeff() / 2));

  const std::string material =
      o.String("material", "lambertian", {"lambertian", "retroreflective"});
  if (material == "retroreflective") {
    obj.material.kind = Material::Kind::kRetroReflective;
    obj.material.reflectivity = o.Number("reflectivity", kBlackSheetingGain, kGainRange);
  } else {
    obj.material.kind = Material::Kind::kLambertian;
    obj.material.reflectivity = o.Number("reflectivity", 0.5, kAlbedoRange);
  }
  obj.dynamic = o.Bool("dynamic", false);
  obj.mass = o.Number("mass_g", obj.mass * 1e3, {0, 100000, true}) * 1e-3;
  obj.friction = o.Number("friction", obj.friction, {0, 10, true});
  obj.vibration_um = o.Number("vibration_um", obj.vibration_um, {0, 1e4});
  obj.vibration_correlation_time_s = o.Number(
      "vibration_correlation_time_s", obj.vibration_correlation_time_s, {0, 1e6, true});
  return obj;
}

}  // namespace

common::RigidTransform CameraPoseFromLookAt(const Vector3& position_W, const Vector3& look_at_W,
                                            const Vector3& up_W, double roll) {
  const Vector3 view = look_at_W - position_W;
  if (!(view.norm() > 1e-9)) {
    throw std::invalid_argument("camera pose: the look-at point equals the position");
  }
  const Vector3 z = view.normalized();
  const Vector3 x_raw = z.cross(up_W);
  if (!(x_raw.norm() > 1e-9 * std::max(1.0, up_W.norm()))) {
    throw std::invalid_argument("camera pose: 'up' is zero or parallel to the view direction");
  }
  const Vector3 x0 = x_raw.normalized();
  const Vector3 y0 = z.cross(x0);
  // Rolling the frame by `roll` about z_C.
  const Vector3 x = std::cos(roll) * x0 + std::sin(roll) * y0;
  const Vector3 y = z.cross(x);
  Matrix3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return common::MakeTransform(R, position_W);
}

RigidTransform SceneArm::X_WB() const {
  return common::MakeTransform(Eigen::AngleAxisd(base_yaw, Vector3::UnitZ()).toRotationMatrix(),
                               base_position_W);
}

double SceneGripper::Opening(double pulse_us) const {
  return std::clamp(max_opening * (pulse_us - closed_us) / (open_us - closed_us), 0.0,
                    max_opening);
}

double SceneArm::GripperOpening(double gripper_angle) const {
  const arm::ServoMap& map = model.servo(arm::Joint::kGripper);
  const double pulse_us = 1500 + (common::RadToDeg(gripper_angle) - map.offset_deg) /
                                     map.gain_deg_per_us;
  return gripper.Opening(pulse_us);
}

const std::string& DefaultSceneYaml() {
  static const std::string text = kDefaultSceneYaml;
  return text;
}

Scene DefaultScene() {
  return ReadScene(YamlNode::LoadString(DefaultSceneYaml(), "embedded default scene"));
}

Scene ReadScene(const YamlNode& root) {
  Scene scene;
  const double seed = root.Number("seed", 1, {0, kMaxSeed});
  if (seed != std::floor(seed)) root.Fail("seed", "expected a whole number in [0, 2^53]");
  scene.seed = static_cast<std::uint64_t>(seed);

  const YamlNode physics = root.Map("physics");
  scene.physics.timestep =
      physics.Number("timestep_ms", scene.physics.timestep * 1e3, {0.01, 10}) * 1e-3;
  scene.physics.kinematic_at_rest =
      physics.Bool("kinematic_at_rest", scene.physics.kinematic_at_rest);

  scene.camera = ReadCamera(root.Map("camera"));
  scene.arm = ReadArm(root);

  const std::vector<YamlNode> objects = root.List("objects");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const YamlNode& o = objects[i];
    if (!o.raw().IsMap()) {
      throw std::invalid_argument(o.Where() +
                                  ": expected a map {shape, size_mm, position_mm, ...}");
    }
    SceneObject obj = ReadObject(o, static_cast<int>(i));
    for (const SceneObject& other : scene.objects) {
      if (other.name == obj.name) o.Fail("name", "\"" + obj.name + "\" is already the name of another object");
    }
    // Orientation: `axis` (a direction, or "camera": towards the camera's position) and a
    // spin `rotation_deg` about it.
    Vector3 axis = Vector3::UnitZ();
    if (o.Has("axis") && o.raw()["axis"].IsScalar()) {
      o.String("axis", "camera", {"camera"});
      axis = scene.camera.position_W - obj.position_W;
      if (!(axis.norm() > 1e-9)) o.Fail("axis", "the object sits at the camera's position");
      axis.normalize();
    } else {
      axis = UnitDirection(o, "axis", axis);
    }
    const double spin = DegToRad(o.Number("rotation_deg", 0, kAngleRangeDeg));
    Vector3 x0 = Vector3::UnitX() - Vector3::UnitX().dot(axis) * axis;
    if (x0.norm() < 1e-6) x0 = Vector3::UnitY() - Vector3::UnitY().dot(axis) * axis;
    x0.normalize();
    const Vector3 y0 = axis.cross(x0);
    obj.R_WO.col(0) = std::cos(spin) * x0 + std::sin(spin) * y0;
    obj.R_WO.col(2) = axis;
    obj.R_WO.col(1) = axis.cross(obj.R_WO.col(0));
    scene.objects.push_back(std::move(obj));
  }

  const YamlNode t = root.Map("table");
  scene.table.present = t.Bool("present", true);
  scene.table.center_W =
      Pair(t, "center_mm", scene.table.center_W * 1e3, kCoordinateRangeMm) * 1e-3;
  scene.table.size = Pair(t, "size_mm", scene.table.size * 1e3, kSizeRangeMm) * 1e-3;
  scene.table.reflectivity = t.Number("reflectivity", scene.table.reflectivity, kAlbedoRange);

  const YamlNode w = root.Map("wall");
  scene.wall.present = w.Bool("present", true);
  scene.wall.position_W = VectorMm(w, "position_mm", scene.wall.position_W);
  scene.wall.normal_W = UnitDirection(w, "normal", scene.wall.normal_W);
  scene.wall.size = Pair(w, "size_mm", scene.wall.size * 1e3, kSizeRangeMm) * 1e-3;
  scene.wall.reflectivity = w.Number("reflectivity", scene.wall.reflectivity, kAlbedoRange);

  root.CheckAllKeysUsed();
  return scene;
}

Scene LoadScene(const std::filesystem::path& path) {
  Scene scene = ReadScene(YamlNode::LoadFile(path));
  scene.source = path.string();
  return scene;
}

}  // namespace tofarm::sim
