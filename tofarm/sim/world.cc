#include "tofarm/sim/world.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "tofarm/common/units.h"
#include "tofarm/sim/arm_masses.h"

namespace tofarm::sim {
namespace {

using common::Matrix3;
using common::RigidTransform;
using common::Vector2;
using common::Vector3;
using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// Shapes of the arm's parts (metres), close to an AL5D's: the parts stay within 40 mm of
// the arm's centre plane so that the target discs (44 mm out) are in front of them.
constexpr double kDiscThickness = 0.002;
constexpr double kSlabThickness = 0.020;  // table and wall panels
// Fingers: plates behind pads; the pads' inner faces are the finger bodies' y = 0 planes.
constexpr double kPadThickness = 0.001;
constexpr double kPadHalfSize = 0.003;  // along the finger (x) and its height (z)
constexpr double kFingerPlateThickness = 0.004;
constexpr double kFingerHalfHeight = 0.010;
// Servo loop of a joint without compliance: natural frequency and damping ratio at the
// joint's largest inertia (the arm stretched out); reflected rotor inertia of each servo.
constexpr double kServoLoopHz = 25;
constexpr double kServoDampingRatio = 1;
constexpr double kArmatureKgM2 = 0.002;
// Fingers: position gain, reflected inertia and damping of the geared pair.
constexpr double kFingerGainNPerM = 2000;
constexpr double kFingerArmatureKg = 0.01;
constexpr double kFingerDampingNSPerM = 12;
// Contacts of dynamic objects: stiffer than MuJoCo's default (0.02 s) so that a 5 N grip
// sinks the pads by a few hundredths of a millimetre, not by one.
constexpr double kObjectContactTimeConstant = 0.004;  // s, >= 2 timesteps

// 17 significant digits: the MJCF reproduces every double exactly.
struct Writer {
  std::ostringstream out;
  Writer() { out << std::setprecision(17); }
  std::string V(const Vector3& v) {
    std::ostringstream s;
    s << std::setprecision(17) << v.x() << ' ' << v.y() << ' ' << v.z();
    return s.str();
  }
  std::string Q(const Matrix3& R) {
    const Eigen::Quaterniond q(R);
    std::ostringstream s;
    s << std::setprecision(17) << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z();
    return s.str();
  }
  std::string Gray(double reflectivity) {
    const double g = std::clamp(reflectivity, 0.0, 1.0);
    std::ostringstream s;
    s << std::setprecision(4) << g << ' ' << g << ' ' << g << " 1";
    return s.str();
  }
};

// Rotation whose z axis is `z` and whose x axis is horizontal where possible.
Matrix3 FrameWithZ(const Vector3& z_in) {
  const Vector3 z = z_in.normalized();
  Vector3 x = Vector3::UnitZ().cross(z);
  if (x.norm() < 1e-9) x = Vector3::UnitX();
  x.normalize();
  Matrix3 R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

// Rotation taking local z to +y (a disc facing the targets' side).
Matrix3 DiscRotation() {
  return Eigen::AngleAxisd(-common::kPi / 2, Vector3::UnitX()).toRotationMatrix();
}

void BoxGeom(Writer& w, const std::string& name, const Vector3& pos, const Vector3& half,
             double reflectivity, const std::string& indent) {
  w.out << indent << "<geom name=\"" << name << "\" type=\"box\" pos=\"" << w.V(pos) << "\" size=\""
        << w.V(half) << "\" rgba=\"" << w.Gray(reflectivity) << "\"/>\n";
}

void DiscGeom(Writer& w, arm::Target target, const Vector3& face_centre, double radius,
              const std::string& indent) {
  const std::string_view name = arm::TargetName(target);
  const Vector3 centre = face_centre - Vector3(0, kDiscThickness / 2, 0);
  w.out << indent << "<geom name=\"target_" << name << "\" type=\"cylinder\" pos=\"" << w.V(centre)
        << "\" quat=\"" << w.Q(DiscRotation()) << "\" size=\"" << radius << ' '
        << kDiscThickness / 2 << "\" rgba=\"0.85 0.85 0.9 1\"/>\n";
  w.out << indent << "<site name=\"target_" << name << "\" pos=\"" << w.V(face_centre)
        << "\" size=\"0.003\"/>\n";
}

// The parts of `shape` fixed to `link`, as geoms of the link's body (arm_shape.h).
void ShapeGeoms(Writer& w, const arm::ArmShape& shape, arm::ShapeLink link, double reflectivity,
                const std::string& indent) {
  for (const arm::ShapePrimitive& p : shape.parts) {
    if (p.link != link) continue;
    const bool box = p.kind == arm::ShapePrimitive::Kind::kBox;
    w.out << indent << "<geom name=\"" << p.name << "\" type=\"" << (box ? "box" : "cylinder")
          << "\" pos=\"" << w.V(p.centre) << "\" quat=\"" << w.Q(p.R_LP) << "\" size=\"";
    if (box) {
      w.out << w.V(p.half);
    } else {
      w.out << p.half.x() << ' ' << p.half.z();
    }
    w.out << "\" rgba=\"" << w.Gray(reflectivity) << "\"/>\n";
  }
}

// A point mass and where it sits along a link's x axis.
struct PointMass {
  double m, x;
};

// <inertial> of point masses along the body's x axis (a slender link: no inertia about x
// beyond a floor that keeps the body's inertia positive).
void Inertial(Writer& w, const std::vector<PointMass>& masses, const std::string& indent) {
  double m = 0, mx = 0;
  for (const PointMass& p : masses) m += p.m, mx += p.m * p.x;
  const double x = mx / m;
  double i_yz = 1e-6;
  for (const PointMass& p : masses) i_yz += p.m * (p.x - x) * (p.x - x);
  w.out << indent << "<inertial pos=\"" << x << " 0 0\" mass=\"" << m << "\" diaginertia=\""
        << 1e-6 << ' ' << i_yz << ' ' << i_yz << "\"/>\n";
}

// Largest inertia about a joint (kg·m²): the masses beyond it with the arm stretched out,
// at their distances from the joint, plus the servo's reflected rotor inertia.
double StretchedInertia(const std::vector<PointMass>& beyond, double joint_x) {
  double i = kArmatureKgM2;
  for (const PointMass& p : beyond) i += p.m * (p.x - joint_x) * (p.x - joint_x);
  return i;
}

void WriteArm(Writer& w, const SceneArm& a, std::ostringstream& actuators) {
  const arm::ArmGeometry& g = a.model.geometry;
  const double r = a.reflectivity;
  const double off = g.target_offset;
  const double disc_r = g.target_diameter / 2;
  const RigidTransform X_WB = a.X_WB();
  // arm.shape: the links' boxes (arm::BoxesShape) or the AL5D's parts (arm::Al5dShape); the
  // fingers stay the simulator's own, on their slides.
  const arm::ArmShape shape = arm::MakeArmShape(a.shape, g, a.base_position_W.z(), -1);
  using arm::ShapeLink;
  const double L1 = g.shoulder_elbow, L2 = g.elbow_wrist, L3 = g.wrist_tool;
  const double palm_end = std::max(0.03, L3 - 0.04);
  // Fingers from the palm's end to 10 mm beyond the tool centre point.
  const double finger_len = L3 + 0.01 - palm_end;
  const double finger_x = palm_end + finger_len / 2;  // in the hand's frame
  // The palm's mass sits where the gripper's centre of mass stays halfway to the TCP.
  const double palm_mass = kGripperMass - 2 * kFingerMass;
  const double palm_x = (kGripperMass * L3 / 2 - 2 * kFingerMass * finger_x) / palm_mass;
  // The masses with the arm stretched out along x from the shoulder (GravityDroop's).
  const std::vector<PointMass> stretched = {{kUpperArmMass, L1 / 2},
                                            {kElbowServoMass, L1},
                                            {kForearmMass, L1 + L2 / 2},
                                            {kWristServoMass, L1 + L2},
                                            {kGripperMass, L1 + L2 + L3 / 2}};
  const std::vector<PointMass> beyond_elbow(stretched.begin() + 2, stretched.end());
  const std::vector<PointMass> beyond_wrist(stretched.begin() + 4, stretched.end());
  const double inertia[4] = {StretchedInertia(stretched, 0), StretchedInertia(stretched, 0),
                             StretchedInertia(beyond_elbow, L1),
                             StretchedInertia(beyond_wrist, L1 + L2)};
  const double omega = 2 * common::kPi * kServoLoopHz;
  const char* names[4] = {"base", "shoulder", "elbow", "wrist"};
  double kp[4], damping[4];
  for (int k = 0; k < 4; ++k) {
    kp[k] = inertia[k] * omega * omega;
    damping[k] = 2 * kServoDampingRatio * inertia[k] * omega;
    actuators << "    <position name=\"servo_" << names[k] << "\" joint=\"" << names[k]
              << "\" kp=\"" << kp[k] << "\" ctrllimited=\"false\"/>\n";
  }
  auto joint = [&](int k, const char* axis) {
    std::ostringstream s;
    s << std::setprecision(17) << "<joint name=\"" << names[k] << "\" type=\"hinge\" axis=\""
      << axis << "\" damping=\"" << damping[k] << "\" armature=\"" << kArmatureKgM2 << "\"/>\n";
    return s.str();
  };

  w.out << "    <body name=\"arm_base\" childclass=\"arm\" pos=\"" << w.V(X_WB.translation())
        << "\" quat=\"" << w.Q(X_WB.linear()) << "\">\n";
  // The fixed base housing reaches down to the table (W's z = 0) when B is above it.
  ShapeGeoms(w, shape, ShapeLink::kBase, r, "      ");
  w.out << "      <body name=\"turret\">\n"
        << "        " << joint(0, "0 0 1");
  Inertial(w, {{kTurretMass, 0}}, "        ");
  ShapeGeoms(w, shape, ShapeLink::kTurret, r, "        ");
  // Hinges about −y: a positive angle lifts the link's x axis towards B's z (elevation).
  w.out << "        <body name=\"upper_arm\">\n"
        << "          " << joint(1, "0 -1 0");
  Inertial(w, {{kUpperArmMass, L1 / 2}, {kElbowServoMass, L1}}, "          ");
  ShapeGeoms(w, shape, ShapeLink::kUpperArm, r, "          ");
  if (a.discs) DiscGeom(w, arm::Target::kShoulder, {0, off, 0}, disc_r, "          ");
  w.out << "          <body name=\"forearm\" pos=\"" << L1 << " 0 0\">\n"
        << "            " << joint(2, "0 -1 0");
  Inertial(w, {{kForearmMass, L2 / 2}, {kWristServoMass, L2}}, "            ");
  ShapeGeoms(w, shape, ShapeLink::kForearm, r, "            ");
  if (a.discs) DiscGeom(w, arm::Target::kElbow, {0, off, 0}, disc_r, "            ");
  w.out << "            <body name=\"hand\" pos=\"" << L2 << " 0 0\">\n"
        << "              " << joint(3, "0 -1 0");
  Inertial(w, {{palm_mass, palm_x}}, "              ");
  ShapeGeoms(w, shape, ShapeLink::kHand, r, "              ");
  if (a.discs) DiscGeom(w, arm::Target::kWrist, {0, off, 0}, disc_r, "              ");
  if (a.discs && g.tool_target) DiscGeom(w, arm::Target::kTool, {*g.tool_target, off, 0}, disc_r, "              ");
  w.out << "              <site name=\"tcp\" pos=\"" << L3 << " 0 0\" size=\"0.004\"/>\n";
  // Two fingers on slides, each at half the opening; the pads' inner faces are at the finger
  // body's y = 0, so the opening is the sum of the two slides.
  const double half_max = a.gripper.max_opening / 2;
  const double tcp_x = L3 - palm_end;  // in the finger's frame
  for (const int side : {+1, -1}) {
    const std::string name = side > 0 ? "finger_left" : "finger_right";
    const std::string in = "                ";
    w.out << "              <body name=\"" << name << "\" pos=\"" << palm_end << " 0 0\">\n"
          << in << "<joint name=\"" << name << "\" type=\"slide\" axis=\"0 " << side
          << " 0\" limited=\"true\" range=\"0 " << half_max << "\" damping=\""
          << kFingerDampingNSPerM << "\" armature=\"" << kFingerArmatureKg << "\"/>\n";
    Inertial(w, {{kFingerMass, finger_len / 2}}, in);
    BoxGeom(w, name, {finger_len / 2, side * (kPadThickness + kFingerPlateThickness / 2), 0},
            {finger_len / 2, kFingerPlateThickness / 2, kFingerHalfHeight}, r, in);
    // Pads: 3 along the finger × 2 across, around the tool centre point (MuJoCo makes one
    // contact per convex pair, so several pads make a grasp hold against tilting).
    int pad = 0;
    for (const double dx : {-0.008, -0.0015, 0.005}) {
      for (const double dz : {-0.005, 0.005}) {
        BoxGeom(w, name + "_pad" + std::to_string(pad++),
                {tcp_x + dx, side * kPadThickness / 2, dz},
                {kPadHalfSize, kPadThickness / 2, kPadHalfSize}, r, in);
      }
    }
    w.out << "              </body>\n";
    actuators << "    <position name=\"" << name << "\" joint=\"" << name << "\" kp=\""
              << kFingerGainNPerM << "\" ctrllimited=\"false\" forcelimited=\"true\" "
              << "forcerange=\"" << -a.gripper.max_force << ' ' << a.gripper.max_force
              << "\"/>\n";
  }
  w.out << "            </body>\n"
        << "          </body>\n"
        << "        </body>\n"
        << "      </body>\n"
        << "    </body>\n";
}

// Conservative bounds of a sphere's projection on the normalised image plane (x/z, y/z);
// false when the sphere reaches the camera's z = 0 plane (it may then cover any direction).
bool ProjectSphere(const Vector3& p_C, double r, Vector2& lo, Vector2& hi) {
  const double zz = p_C.z() * p_C.z() - r * r;
  if (p_C.z() <= r || zz <= 1e-12) return false;
  for (int k = 0; k < 2; ++k) {
    const double a = p_C[k];
    const double disc = std::sqrt(std::max(0.0, a * a + p_C.z() * p_C.z() - r * r));
    lo[k] = (a * p_C.z() - r * disc) / zz;
    hi[k] = (a * p_C.z() + r * disc) / zz;
  }
  return true;
}

}  // namespace

std::string BuildMjcf(const Scene& scene) {
  for (const SceneObject& o : scene.objects) {
    if (const std::string why = ObjectNameProblem(o.name); !why.empty()) {
      throw std::invalid_argument("scene object \"" + o.name.substr(0, 64) + "\": " + why);
    }
  }
  Writer w;
  // Contact classes: static geoms (table, wall, fixed objects) and the arm touch dynamic
  // objects only; dynamic objects touch everything.
  w.out << "<mujoco model=\"tofarm_scene\">\n"
        << "  <!-- Written by tofarm (docs/scene.md): the physical cell. -->\n"
        << "  <compiler angle=\"radian\" inertiafromgeom=\"auto\"/>\n"
        << "  <option timestep=\"" << scene.physics.timestep
        << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"10\"/>\n"
        << "  <size njmax=\"2000\" nconmax=\"400\"/>\n"
        << "  <default>\n"
        << "    <geom contype=\"0\" conaffinity=\"0\"/>\n"
        << "    <default class=\"static\"><geom contype=\"2\" conaffinity=\"0\"/></default>\n"
        << "    <default class=\"arm\"><geom contype=\"4\" conaffinity=\"0\"/></default>\n"
        << "    <default class=\"dynamic\"><geom contype=\"1\" conaffinity=\"7\" priority=\"1\" "
           "condim=\"3\" solref=\"" << kObjectContactTimeConstant << " 1\" "
           "solimp=\"0.95 0.99 0.001\"/></default>\n"
        << "  </default>\n"
        << "  <visual><headlight ambient=\"0.4 0.4 0.4\"/></visual>\n"
        << "  <worldbody>\n"
        << "    <light pos=\"0 0.5 2\" dir=\"0 -0.2 -1\"/>\n";
  // The ToF camera. MuJoCo's cameras look along their −z with y up, so x_C and −y_C.
  const SceneCamera& cam = scene.camera;
  const RigidTransform X_WC = cam.X_WC();
  const auto& k = cam.model.intrinsics;
  const double fovy_deg = common::RadToDeg(2 * std::atan(k.height / 2.0 / k.fy));
  w.out << "    <camera name=\"tof\" pos=\"" << w.V(X_WC.translation()) << "\" xyaxes=\""
        << w.V(X_WC.linear().col(0)) << ' ' << w.V(-X_WC.linear().col(1)) << "\" fovy=\""
        << fovy_deg << "\"/>\n";
  if (scene.table.present) {
    const auto& t = scene.table;
    w.out << "    <!-- table -->\n";
    w.out << "    <geom name=\"table\" class=\"static\" type=\"box\" pos=\""
          << w.V({t.center_W.x(), t.center_W.y(), -kSlabThickness / 2}) << "\" size=\""
          << w.V({t.size.x() / 2, t.size.y() / 2, kSlabThickness / 2}) << "\" rgba=\""
          << w.Gray(t.reflectivity) << "\"/>\n";
  }
  if (scene.wall.present) {
    const auto& wall = scene.wall;
    const Matrix3 R = FrameWithZ(wall.normal_W);
    const Vector3 centre = wall.position_W - wall.normal_W * (kSlabThickness / 2);
    w.out << "    <geom name=\"wall\" class=\"static\" type=\"box\" pos=\"" << w.V(centre)
          << "\" quat=\"" << w.Q(R) << "\" size=\"" << wall.size.x() / 2 << ' '
          << wall.size.y() / 2 << ' ' << kSlabThickness / 2 << "\" rgba=\""
          << w.Gray(wall.reflectivity) << "\"/>\n";
  }
  for (const SceneObject& o : scene.objects) {
    std::string type, size;
    std::ostringstream s;
    s << std::setprecision(17);
    switch (o.shape) {
      case SceneObject::Shape::kCylinder:
        type = "cylinder";
        s << o.size.x() / 2 << ' ' << o.size.y() / 2;
        break;
      case SceneObject::Shape::kBox:
        type = "box";
        s << o.size.x() / 2 << ' ' << o.size.y() / 2 << ' ' << o.size.z() / 2;
        break;
      case SceneObject::Shape::kSphere:
        type = "sphere";
        s << o.size.x() / 2;
        break;
    }
    const bool retro = o.material.kind == Material::Kind::kRetroReflective;
    const std::string rgba = retro ? "0.85 0.85 0.9 1" : w.Gray(o.material.reflectivity);
    if (o.dynamic) {
      w.out << "    <body name=\"" << o.name << "\" pos=\"" << w.V(o.position_W) << "\" quat=\""
            << w.Q(o.R_WO) << "\">\n"
            << "      <freejoint name=\"" << o.name << "\"/>\n"
            << "      <geom name=\"" << o.name << "\" class=\"dynamic\" type=\"" << type
            << "\" size=\"" << s.str() << "\" mass=\"" << o.mass << "\" friction=\""
            << o.friction << " 0.005 0.0001\" rgba=\"" << rgba << "\"/>\n"
            << "    </body>\n";
    } else {
      w.out << "    <geom name=\"" << o.name << "\" class=\"static\" type=\"" << type
            << "\" pos=\"" << w.V(o.position_W) << "\" quat=\"" << w.Q(o.R_WO) << "\" size=\""
            << s.str() << "\" rgba=\"" << rgba << "\"/>\n";
    }
  }
  std::ostringstream actuators;
  actuators << std::setprecision(17);
  if (scene.arm.present) WriteArm(w, scene.arm, actuators);
  w.out << "  </worldbody>\n";
  if (scene.arm.present) {
    // The fingers are geared together: the right one follows the left.
    w.out << "  <equality>\n"
          << "    <joint name=\"finger_gear\" joint1=\"finger_right\" joint2=\"finger_left\" "
             "polycoef=\"0 1 0 0 0\"/>\n"
          << "  </equality>\n"
          << "  <actuator>\n"
          << actuators.str() << "  </actuator>\n";
  }
  w.out << "</mujoco>\n";
  return w.out.str();
}

// A grid over the normalised image plane of the viewpoint. Each cell lists the geoms whose
// projected bounds overlap it, nearest first. Where a cell lies wholly inside the projection
// of one front face of a box, every ray through the cell that reaches the box enters it
// through that face, so the entry carries the face's plane and the ray is intersected with
// the plane directly; this gives the same hit as mju_rayGeom (world_test compares every
// pixel's ray with mj_ray) at a fraction of the cost, which matters for the table and wall
// that fill most of the image.
struct World::Grid {
  struct Face {
    Vector3 normal_W;  // unit, facing the origin
    double numerator;  // n · (point on face − origin): t = numerator / (n · d)
  };
  struct Entry {
    int geom;
    int face;  // index into `faces`, or −1: intersect with mju_rayGeom
  };
  bool valid = false;
  Vector3 origin_W;
  Matrix3 R_CW;
  Vector2 lo, hi;  // extent of the grid on the normalised image plane
  int nx = 0, ny = 0;
  double inv_cell_x = 0, inv_cell_y = 0;
  std::vector<int> start;      // nx * ny + 1 offsets into `entries`
  std::vector<Entry> entries;  // nearest first within a cell
  std::vector<Face> faces;
  std::vector<double> near;  // per geom: a lower bound of its distance from the origin
  std::vector<Entry> all;    // every geom, for rays outside the grid
};

World::World(const Scene& scene) : scene_(scene), mjcf_(BuildMjcf(scene)), grid_(new Grid) {
  // Load from MuJoCo's virtual file system: no temporary file.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kName = "tofarm_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(mjcf_.size())) != 0) {
    throw std::runtime_error("MuJoCo: cannot allocate the scene's MJCF in the virtual file system");
  }
  const int index = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[index], mjcf_.data(), mjcf_.size());
  char error[1000] = "";
  model_ = mj_loadXML(kName, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (model_ == nullptr) {
    // MuJoCo names the MJCF element; the scene's file is ours to name.
    throw std::runtime_error((scene.source.empty() ? std::string("the scene") : scene.source) +
                             ": MuJoCo could not build it: " + error);
  }
  data_ = mj_makeData(model_);

  materials_.assign(static_cast<std::size_t>(model_->ngeom), Material{});
  for (int g = 0; g < model_->ngeom; ++g) {
    const char* raw = mj_id2name(model_, mjOBJ_GEOM, g);
    const std::string name = raw ? raw : "";
    Material& m = materials_[static_cast<std::size_t>(g)];
    if (name == "table") {
      m.reflectivity = scene_.table.reflectivity;
    } else if (name == "wall") {
      m.reflectivity = scene_.wall.reflectivity;
    } else if (name.rfind("target_", 0) == 0) {
      m.kind = Material::Kind::kRetroReflective;
      m.reflectivity = scene_.arm.target_gain;
    } else {
      m.reflectivity = scene_.arm.reflectivity;
      for (const SceneObject& o : scene_.objects) {
        if (o.name == name) m = o.material;
      }
    }
  }
  for (const SceneObject& o : scene_.objects) {
    object_geoms_.push_back(o.dynamic ? -1 : mj_name2id(model_, mjOBJ_GEOM, o.name.c_str()));
  }
  if (scene_.arm.present) {
    for (const char* j : {"base", "shoulder", "elbow", "wrist", "finger_left", "finger_right"}) {
      const int id = mj_name2id(model_, mjOBJ_JOINT, j);
      joint_qpos_.push_back(model_->jnt_qposadr[id]);
    }
    for (const arm::Target t : arm::kAllTargets) {
      const std::string site = "target_" + std::string(arm::TargetName(t));
      const int id = mj_name2id(model_, mjOBJ_SITE, site.c_str());
      if (id >= 0) {
        target_sites_.push_back(id);
        target_ids_.push_back(t);
      }
    }
    tcp_site_ = mj_name2id(model_, mjOBJ_SITE, "tcp");
    const arm::JointAngles q =
        arm::AnglesFromPulses(scene_.arm.model, scene_.arm.initial_pulses_us);
    const double gripper = common::DegToRad(
        scene_.arm.model.servo(arm::Joint::kGripper).AngleDeg(scene_.arm.initial_pulses_us[4]));
    SetJoints(q, gripper);
  } else {
    mj_kinematics(model_, data_);
  }
  SetViewpoint(scene_.camera.X_WC(), tof::CameraModel(scene_.camera.model));
}

World::~World() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

int World::geom_count() const { return model_->ngeom; }

void World::SetJoints(const arm::JointAngles& q, double gripper_angle) {
  if (!scene_.arm.present) return;
  if (q.base == joints_.base && q.shoulder == joints_.shoulder && q.elbow == joints_.elbow &&
      q.wrist == joints_.wrist && gripper_angle == gripper_angle_ && kinematics_done_) {
    return;
  }
  kinematics_done_ = true;
  joints_ = q;
  gripper_angle_ = gripper_angle;
  const double half_gap = scene_.arm.GripperOpening(gripper_angle) / 2;
  const double values[] = {q.base, q.shoulder, q.elbow, q.wrist, half_gap, half_gap};
  for (std::size_t i = 0; i < joint_qpos_.size(); ++i) data_->qpos[joint_qpos_[i]] = values[i];
  mj_kinematics(model_, data_);
  RebuildGrid();
}

void World::SetObjectOffsets(const std::vector<Vector3>& offset_W) {
  if (offset_W.size() != scene_.objects.size()) {
    throw std::invalid_argument("World::SetObjectOffsets: " + std::to_string(offset_W.size()) +
                                " offsets for " + std::to_string(scene_.objects.size()) +
                                " objects");
  }
  for (std::size_t i = 0; i < offset_W.size(); ++i) {
    const int g = object_geoms_[i];
    if (g < 0) continue;
    const Vector3 p = scene_.objects[i].position_W + offset_W[i];
    for (int k = 0; k < 3; ++k) model_->geom_pos[3 * g + k] = p[k];
  }
  Refresh(true);
}

void World::Refresh(bool rebuild_grid) {
  kinematics_done_ = false;
  mj_kinematics(model_, data_);
  if (rebuild_grid) RebuildGrid();
}

void World::SetViewpoint(const RigidTransform& X_WC, const tof::CameraModel& camera) {
  Grid& g = *grid_;
  g.origin_W = X_WC.translation();
  g.R_CW = X_WC.linear().transpose();
  // The grid spans every pixel's ray with a margin of two pixels for the sub-pixel rays.
  Vector2 lo(1e9, 1e9), hi(-1e9, -1e9);
  bool ok = true;
  for (const Vector3& r : camera.rays()) {
    if (r.z() <= 1e-6) {
      ok = false;
      break;
    }
    const Vector2 xn(r.x() / r.z(), r.y() / r.z());
    lo = lo.cwiseMin(xn);
    hi = hi.cwiseMax(xn);
  }
  g.nx = std::max(1, camera.width() / 2);
  g.ny = std::max(1, camera.height() / 2);
  const Vector2 margin((hi.x() - lo.x()) / camera.width() * 2,
                       (hi.y() - lo.y()) / camera.height() * 2);
  g.lo = lo - margin;
  g.hi = hi + margin;
  g.valid = ok;
  RebuildGrid();
}

namespace {

// True when every point of the rectangle [lo, hi] lies inside the convex quad `q` (corners
// in order), with a small margin.
bool RectInsideQuad(const Vector2& lo, const Vector2& hi, const std::array<Vector2, 4>& q) {
  double area = 0;
  for (int i = 0; i < 4; ++i) {
    const Vector2& a = q[static_cast<std::size_t>(i)];
    const Vector2& b = q[static_cast<std::size_t>((i + 1) % 4)];
    area += a.x() * b.y() - a.y() * b.x();
  }
  if (std::abs(area) < 1e-15) return false;
  const double sign = area > 0 ? 1 : -1;
  const Vector2 corners[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  for (int i = 0; i < 4; ++i) {
    const Vector2& a = q[static_cast<std::size_t>(i)];
    const Vector2& b = q[static_cast<std::size_t>((i + 1) % 4)];
    const Vector2 e = b - a;
    const double margin = 1e-9 * e.norm();
    for (const Vector2& c : corners) {
      const Vector2 r = c - a;
      if (sign * (e.x() * r.y() - e.y() * r.x()) <= margin) return false;
    }
  }
  return true;
}

}  // namespace

void World::RebuildGrid() {
  Grid& g = *grid_;
  const int ngeom = model_->ngeom;
  g.all.resize(static_cast<std::size_t>(ngeom));
  for (int i = 0; i < ngeom; ++i) g.all[static_cast<std::size_t>(i)] = {i, -1};
  if (!g.valid || g.nx == 0) return;
  g.inv_cell_x = g.nx / (g.hi.x() - g.lo.x());
  g.inv_cell_y = g.ny / (g.hi.y() - g.lo.y());
  const double cell_w = 1.0 / g.inv_cell_x, cell_h = 1.0 / g.inv_cell_y;
  g.near.assign(static_cast<std::size_t>(ngeom), 0.0);
  g.faces.clear();
  // Per geom: the cell rectangle it may cover and, for boxes, its front faces' projections.
  struct FrontFace {
    int face;  // index into g.faces
    std::array<Vector2, 4> quad;
  };
  struct Cover {
    int geom, x0, x1, y0, y1;
    std::vector<FrontFace> fronts;
  };
  std::vector<Cover> covers;
  for (int id = 0; id < ngeom; ++id) {
    const Vector3 pos = Eigen::Map<const Vector3>(data_->geom_xpos + 3 * id);
    const RowMatrix3 R = Eigen::Map<const RowMatrix3>(data_->geom_xmat + 9 * id);
    const double* size = model_->geom_size + 3 * id;
    const int type = model_->geom_type[id];
    const Vector3 p_C = g.R_CW * (pos - g.origin_W);
    Vector2 lo, hi;
    bool bounded = false;
    double near = 0;
    Cover cover{id, 0, g.nx - 1, 0, g.ny - 1, {}};
    if (type == mjGEOM_BOX) {
      // Exact bounds of a box: its eight corners' projections, when all are in front.
      bounded = true;
      lo.setConstant(1e18);
      hi.setConstant(-1e18);
      std::array<Vector3, 8> corners_W;
      std::array<Vector2, 8> projected;
      for (int c = 0; c < 8 && bounded; ++c) {
        const Vector3 local((c & 1 ? 1 : -1) * size[0], (c & 2 ? 1 : -1) * size[1],
                            (c & 4 ? 1 : -1) * size[2]);
        corners_W[static_cast<std::size_t>(c)] = pos + R * local;
        const Vector3 q = g.R_CW * (corners_W[static_cast<std::size_t>(c)] - g.origin_W);
        if (q.z() <= 1e-6) {
          bounded = false;
          break;
        }
        projected[static_cast<std::size_t>(c)] = Vector2(q.x() / q.z(), q.y() / q.z());
        lo = lo.cwiseMin(projected[static_cast<std::size_t>(c)]);
        hi = hi.cwiseMax(projected[static_cast<std::size_t>(c)]);
      }
      // Distance from the origin to the box, a lower bound of any hit distance.
      const Vector3 local = R.transpose() * (g.origin_W - pos);
      const Vector3 outside(std::max(0.0, std::abs(local.x()) - size[0]),
                            std::max(0.0, std::abs(local.y()) - size[1]),
                            std::max(0.0, std::abs(local.z()) - size[2]));
      near = outside.norm();
      if (bounded && near > 0) {
        // Faces turned towards the origin: axis k, side ±1, corners in cyclic order.
        for (int k = 0; k < 3; ++k) {
          const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
          for (const int side : {-1, 1}) {
            const Vector3 n_W = side * R.col(k);
            const Vector3 centre = pos + side * size[k] * R.col(k);
            const double numerator = n_W.dot(centre - g.origin_W);
            if (numerator >= 0) continue;  // faces away (or edge-on)
            FrontFace f;
            const int bit_k = 1 << k, b1 = 1 << k1, b2 = 1 << k2;
            const int base = side > 0 ? bit_k : 0;
            const int order[4] = {base, base | b1, base | b1 | b2, base | b2};
            for (int i = 0; i < 4; ++i)
              f.quad[static_cast<std::size_t>(i)] = projected[static_cast<std::size_t>(order[i])];
            f.face = static_cast<int>(g.faces.size());
            g.faces.push_back({n_W, numerator});
            cover.fronts.push_back(f);
          }
        }
      }
    } else if (type != mjGEOM_PLANE) {
      const double r = model_->geom_rbound[id];
      bounded = ProjectSphere(p_C, r, lo, hi);
      near = std::max(0.0, p_C.norm() - r);
    }
    g.near[static_cast<std::size_t>(id)] = near;
    if (bounded) {
      cover.x0 = static_cast<int>(std::floor((lo.x() - g.lo.x()) * g.inv_cell_x));
      cover.x1 = static_cast<int>(std::floor((hi.x() - g.lo.x()) * g.inv_cell_x));
      cover.y0 = static_cast<int>(std::floor((lo.y() - g.lo.y()) * g.inv_cell_y));
      cover.y1 = static_cast<int>(std::floor((hi.y() - g.lo.y()) * g.inv_cell_y));
      if (cover.x1 < 0 || cover.y1 < 0 || cover.x0 >= g.nx || cover.y0 >= g.ny) continue;
      cover.x0 = std::max(cover.x0, 0);
      cover.y0 = std::max(cover.y0, 0);
      cover.x1 = std::min(cover.x1, g.nx - 1);
      cover.y1 = std::min(cover.y1, g.ny - 1);
    }
    covers.push_back(std::move(cover));
  }
  std::stable_sort(covers.begin(), covers.end(), [&g](const Cover& a, const Cover& b) {
    return g.near[static_cast<std::size_t>(a.geom)] < g.near[static_cast<std::size_t>(b.geom)];
  });
  const std::size_t cells = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
  std::vector<int> counts(cells + 1, 0);
  for (const Cover& c : covers) {
    for (int y = c.y0; y <= c.y1; ++y) {
      for (int x = c.x0; x <= c.x1; ++x) ++counts[static_cast<std::size_t>(y * g.nx + x)];
    }
  }
  g.start.assign(cells + 1, 0);
  for (std::size_t i = 0; i < cells; ++i) g.start[i + 1] = g.start[i] + counts[i];
  g.entries.assign(static_cast<std::size_t>(g.start[cells]), {0, -1});
  std::vector<int> fill(g.start.begin(), g.start.end() - 1);
  for (const Cover& c : covers) {  // in order of distance, so each cell's list is sorted
    for (int y = c.y0; y <= c.y1; ++y) {
      for (int x = c.x0; x <= c.x1; ++x) {
        int face = -1;
        const Vector2 cell_lo(g.lo.x() + x * cell_w, g.lo.y() + y * cell_h);
        const Vector2 cell_hi(cell_lo.x() + cell_w, cell_lo.y() + cell_h);
        for (const FrontFace& f : c.fronts) {
          if (RectInsideQuad(cell_lo, cell_hi, f.quad)) {
            face = f.face;
            break;
          }
        }
        g.entries[static_cast<std::size_t>(fill[static_cast<std::size_t>(y * g.nx + x)]++)] = {
            c.geom, face};
      }
    }
  }
}

bool World::UsesGrid(const Vector3& origin_W) const {
  // Plain scalar code, as in Cast: this runs for every ray of every frame.
  const Vector3& o = grid_->origin_W;
  const double dx = origin_W.x() - o.x(), dy = origin_W.y() - o.y(), dz = origin_W.z() - o.z();
  return grid_->valid && dx * dx + dy * dy + dz * dz < 1e-24;
}

double World::RayGeom(int geom, const Vector3& origin_W, const Vector3& direction_W) const {
  return mju_rayGeom(data_->geom_xpos + 3 * geom, data_->geom_xmat + 9 * geom,
                     model_->geom_size + 3 * geom, origin_W.data(), direction_W.data(),
                     model_->geom_type[geom]);
}

std::optional<RayHit> World::Cast(const Vector3& origin_W, const Vector3& direction_W) const {
  const Grid& g = *grid_;
  const Grid::Entry* begin = g.all.data();
  const Grid::Entry* end = begin + g.all.size();
  bool sorted = false;
  if (UsesGrid(origin_W)) {
    // d_C = R_CW · d_W in plain scalar code (R_CW is column-major): unlike Eigen's product it
    // stays inlined in the sanitizer build, where it was a fifth of a simulated pick's time.
    const double* R = g.R_CW.data();
    const double dx = direction_W.x(), dy = direction_W.y(), dz = direction_W.z();
    const double d_C_x = R[0] * dx + R[3] * dy + R[6] * dz;
    const double d_C_y = R[1] * dx + R[4] * dy + R[7] * dz;
    const double d_C_z = R[2] * dx + R[5] * dy + R[8] * dz;
    if (d_C_z > 1e-9) {
      const double inv_z = 1.0 / d_C_z;
      const int x = static_cast<int>(std::floor((d_C_x * inv_z - g.lo.x()) * g.inv_cell_x));
      const int y = static_cast<int>(std::floor((d_C_y * inv_z - g.lo.y()) * g.inv_cell_y));
      if (x >= 0 && y >= 0 && x < g.nx && y < g.ny) {
        const std::size_t cell = static_cast<std::size_t>(y * g.nx + x);
        begin = g.entries.data() + g.start[cell];
        end = g.entries.data() + g.start[cell + 1];
        sorted = true;
      }
    }
  }
  double best = std::numeric_limits<double>::infinity();
  int best_geom = -1;
  int best_face = -1;
  for (const Grid::Entry* it = begin; it != end; ++it) {
    if (sorted && g.near[static_cast<std::size_t>(it->geom)] > best) break;
    double t;
    if (it->face >= 0) {
      const Grid::Face& f = g.faces[static_cast<std::size_t>(it->face)];
      t = f.numerator / f.normal_W.dot(direction_W);
    } else {
      t = RayGeom(it->geom, origin_W, direction_W);
    }
    if (t >= 0 && t < best) {
      best = t;
      best_geom = it->geom;
      best_face = it->face;
    }
  }
  if (best_geom < 0) return std::nullopt;
  if (best_face >= 0) {
    RayHit hit;
    hit.distance = best;
    hit.normal_W = g.faces[static_cast<std::size_t>(best_face)].normal_W;
    hit.material = materials_[static_cast<std::size_t>(best_geom)];
    return hit;
  }
  return MakeHit(best_geom, best, origin_W, direction_W);
}

std::optional<RayHit> World::CastWithMjRay(const Vector3& origin_W,
                                           const Vector3& direction_W) const {
  int geom = -1;
  const double t =
      mj_ray(model_, data_, origin_W.data(), direction_W.data(), nullptr, 1, -1, &geom);
  if (geom < 0 || t < 0) return std::nullopt;
  return MakeHit(geom, t, origin_W, direction_W);
}

std::optional<RayHit> World::MakeHit(int geom, double distance, const Vector3& origin_W,
                                     const Vector3& direction_W) const {
  // Plain scalar code: this runs for every ray of every frame.
  const double* pos = data_->geom_xpos + 3 * geom;
  const double* m = data_->geom_xmat + 9 * geom;  // row-major R_WG
  const double* size = model_->geom_size + 3 * geom;
  const double d[3] = {origin_W.x() + distance * direction_W.x() - pos[0],
                       origin_W.y() + distance * direction_W.y() - pos[1],
                       origin_W.z() + distance * direction_W.z() - pos[2]};
  double local[3];  // hit point in the geom's frame: R_WGᵀ · d
  for (int i = 0; i < 3; ++i) local[i] = m[i] * d[0] + m[3 + i] * d[1] + m[6 + i] * d[2];
  double n[3] = {0, 0, 1};
  bool side = false;  // a cylinder's side wall
  switch (model_->geom_type[geom]) {
    case mjGEOM_PLANE:
      break;
    case mjGEOM_SPHERE:
      n[0] = local[0], n[1] = local[1], n[2] = local[2];
      break;
    case mjGEOM_ELLIPSOID:
      for (int i = 0; i < 3; ++i) n[i] = local[i] / (size[i] * size[i]);
      break;
    case mjGEOM_CAPSULE:
      n[0] = local[0], n[1] = local[1];
      n[2] = local[2] - std::clamp(local[2], -size[1], size[1]);
      break;
    case mjGEOM_CYLINDER: {
      const double radial = std::hypot(local[0], local[1]) / size[0];
      const double axial = std::abs(local[2]) / size[1];
      if (axial >= radial) {
        n[0] = 0, n[1] = 0, n[2] = local[2];
      } else {
        n[0] = local[0], n[1] = local[1], n[2] = 0;
        side = true;
      }
      break;
    }
    case mjGEOM_BOX: {
      // The face whose slab the hit point is deepest into the boundary of.
      const double f0 = std::abs(local[0]) / size[0];
      const double f1 = std::abs(local[1]) / size[1];
      const double f2 = std::abs(local[2]) / size[2];
      const int k = f0 >= f1 ? (f0 >= f2 ? 0 : 2) : (f1 >= f2 ? 1 : 2);
      n[0] = n[1] = n[2] = 0;
      n[k] = local[k] >= 0 ? 1 : -1;
      break;
    }
    default:  // meshes, height fields: face the ray
      for (int i = 0; i < 3; ++i) {
        n[i] = -(m[i] * direction_W.x() + m[3 + i] * direction_W.y() + m[6 + i] * direction_W.z());
      }
      break;
  }
  Vector3 n_W(m[0] * n[0] + m[1] * n[1] + m[2] * n[2], m[3] * n[0] + m[4] * n[1] + m[5] * n[2],
              m[6] * n[0] + m[7] * n[1] + m[8] * n[2]);
  const double len = n_W.norm();
  if (len > 0) {
    n_W /= len;
  } else {
    n_W = -direction_W;
  }
  if (n_W.dot(direction_W) > 0) n_W = -n_W;
  RayHit hit;
  hit.distance = distance;
  hit.normal_W = n_W;
  hit.material = materials_[static_cast<std::size_t>(geom)];
  // The sheeting covers a target disc's face only: its 2 mm edge is the arm's dark backing.
  // (Retro-reflective, the edge a camera 25-45° off the disc's axis sees added a crescent
  // on one side, 0.3-1 mm of bias on the disc's centre: issue #18.)
  if (side && hit.material.kind == Material::Kind::kRetroReflective) {
    hit.material = Material{Material::Kind::kLambertian, scene_.arm.reflectivity};
  }
  return hit;
}

RigidTransform World::X_WB() const {
  return scene_.arm.present ? scene_.arm.X_WB() : RigidTransform::Identity();
}

std::vector<TargetTruth> World::Targets() const {
  std::vector<TargetTruth> out;
  for (std::size_t i = 0; i < target_sites_.size(); ++i) {
    const int s = target_sites_[i];
    const RowMatrix3 R = Eigen::Map<const RowMatrix3>(data_->site_xmat + 9 * s);
    // The disc's face points along the link's +y axis (the site's frame is the link's).
    out.push_back(
        {target_ids_[i], Eigen::Map<const Vector3>(data_->site_xpos + 3 * s), R.col(1)});
  }
  return out;
}

std::optional<Vector3> World::Tcp_W() const {
  if (tcp_site_ < 0) return std::nullopt;
  return Vector3(Eigen::Map<const Vector3>(data_->site_xpos + 3 * tcp_site_));
}

}  // namespace tofarm::sim
