#pragma once
/// The scene as a MuJoCo model: the table, the wall, the free objects and the arm (base yaw,
/// shoulder, elbow and wrist hinges and a two-finger gripper, links as boxes covered in dark
/// paper) with its retro-reflective target discs, which the ToF sensor simulator sees by
/// casting rays with MuJoCo's ray functions (mj_ray, mju_rayGeom).
///
/// Frames: W world (table top, z up), B arm base, C camera. Lengths are metres, angles rad.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"
#include "tofarm/sim/ray_caster.h"
#include "tofarm/sim/scene.h"
#include "tofarm/tof/camera_model.h"

struct mjModel_;
struct mjData_;

namespace tofarm::sim {

/// The scene as MJCF text (MuJoCo's XML), which MuJoCo's viewer opens: the physical cell
/// (masses, joints, actuators, contacts; docs/scene.md). The arm's joints are
/// named base, shoulder, elbow, wrist (hinges, rad, the conventions of arm_model.h) and
/// finger_left, finger_right (slides, m, each half the opening between the pads), driven by
/// the position actuators servo_base … servo_wrist, finger_left and finger_right; a dynamic
/// object is a body with a free joint, both named as the object; the target discs' visible face centres are the
/// sites target_shoulder, target_elbow, target_wrist, target_tool, the tool centre point is
/// the site tcp and the ToF camera is the MuJoCo camera "tof".
std::string BuildMjcf(const Scene& scene);

/// One target disc's true face centre.
struct TargetTruth {
  arm::Target target = arm::Target::kShoulder;
  common::Vector3 p_W;       ///< centre of the disc's visible face, m
  common::Vector3 normal_W;  ///< unit normal of the visible face
};

class World final : public RayCaster {
 public:
  /// Builds and loads the scene's model and sets the arm to its initial pulse widths (by the
  /// true maps). Throws std::runtime_error with MuJoCo's message when the model fails to load.
  explicit World(const Scene& scene);
  ~World() override;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const Scene& scene() const { return scene_; }
  const std::string& mjcf() const { return mjcf_; }
  bool has_arm() const { return scene_.arm.present; }

  /// Sets the arm's joint angles (rad) and the gripper servo's angle (rad; the fingers open
  /// by SceneArm::GripperOpening) kinematically and updates the kinematics
  /// (mj_kinematics) and the viewpoint's grid. No effect on a scene without an arm, nor
  /// when nothing changed.
  void SetJoints(const arm::JointAngles& q, double gripper_angle);
  const arm::JointAngles& joints() const { return joints_; }
  double gripper_angle() const { return gripper_angle_; }

  /// Prepares fast casting of rays leaving the camera at X_WC through `camera`'s pixels:
  /// a grid over the image plane lists, per cell, the geoms whose projected bounds cover it,
  /// nearest first. Rays from any other origin test every geom.
  void SetViewpoint(const common::RigidTransform& X_WC, const tof::CameraModel& camera);

  /// First hit of the ray (mju_rayGeom on the candidates of the viewpoint's grid cell, or
  /// on every geom): distance, normal facing the ray's origin and the geom's material.
  /// `direction_W` must be a unit vector. Thread-safe (does not modify the world).
  std::optional<RayHit> Cast(const common::Vector3& origin_W,
                             const common::Vector3& direction_W) const override;
  /// The same through one mj_ray call over the whole model (the reference for Cast).
  std::optional<RayHit> CastWithMjRay(const common::Vector3& origin_W,
                                      const common::Vector3& direction_W) const;

  /// The arm base's pose in W (identity when there is no arm).
  common::RigidTransform X_WB() const;
  /// Every target disc's face centre and normal in W at the current joints (empty without
  /// an arm), in the order shoulder, elbow, wrist, tool.
  std::vector<TargetTruth> Targets() const;
  /// The tool centre point in W (nullopt without an arm).
  std::optional<common::Vector3> Tcp_W() const;

  /// Number of geoms in the model.
  int geom_count() const;
  /// True when rays from `origin_W` use the viewpoint's candidate grid.
  bool UsesGrid(const common::Vector3& origin_W) const;

  const mjModel_* model() const { return model_; }
  const mjData_* data() const { return data_; }
  /// The MuJoCo state, for the physical cell (physical_cell.h), which calls Refresh after
  /// changing it.
  mjData_* mutable_data() { return data_; }
  /// Moves every fixed object of the scene by `offset_W[i]` (m, i its index in
  /// Scene::objects) from where the scene puts it (mount vibration, SceneObject::vibration_um)
  /// and updates the kinematics and the viewpoint's grid. Dynamic objects' entries are
  /// ignored. Throws std::invalid_argument when the size differs from the objects'.
  void SetObjectOffsets(const std::vector<common::Vector3>& offset_W);

  /// Recomputes the kinematics (mj_kinematics) from the current qpos and, when
  /// `rebuild_grid`, the viewpoint's grid; the next SetJoints applies its angles again.
  void Refresh(bool rebuild_grid);

 private:
  struct Grid;
  std::optional<RayHit> MakeHit(int geom, double distance, const common::Vector3& origin_W,
                                const common::Vector3& direction_W) const;
  double RayGeom(int geom, const common::Vector3& origin_W,
                 const common::Vector3& direction_W) const;
  void RebuildGrid();

  Scene scene_;
  std::string mjcf_;
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  std::vector<Material> materials_;  // by geom id
  std::vector<int> joint_qpos_;      // qpos address of base, shoulder, elbow, wrist, fingers
  std::vector<int> object_geoms_;    // geom id of each fixed scene object (-1: dynamic)
  std::vector<int> target_sites_;    // site ids in the order of Targets()
  std::vector<arm::Target> target_ids_;  // the target of each of target_sites_
  int tcp_site_ = -1;
  arm::JointAngles joints_;
  double gripper_angle_ = 0;
  bool kinematics_done_ = false;

  std::unique_ptr<Grid> grid_;
};

}  // namespace tofarm::sim
