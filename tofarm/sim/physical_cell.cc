#include "tofarm/sim/physical_cell.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tofarm::sim {
namespace {

using common::Vector3;

// A body that moved less than this (m or rad of any coordinate; the sensor's noise is of
// millimetres) since the last published
// state is not re-published: the camera keeps its render.
constexpr double kPublishTolerance = 1e-6;
// A dynamic object slower than this rests (fast path).
constexpr double kQuietSpeed = 1e-4;         // m/s
constexpr double kQuietAngularSpeed = 1e-3;  // rad/s
// Steps between two checks of the fast path's conditions while stepping.
constexpr int kCheckEvery = 10;

int Id(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("physical cell: the MuJoCo model has no " + name);
  return id;
}

}  // namespace

PhysicalCell::PhysicalCell(World& world, SimServoController& servos, SimClock& clock)
    : world_(world), servos_(servos), clock_(clock) {
  const mjModel* m = world_.model();
  fast_path_ = world_.scene().physics.kinematic_at_rest;
  has_arm_ = world_.has_arm();
  if (has_arm_) {
    const char* joints[] = {"base", "shoulder", "elbow", "wrist"};
    for (int k = 0; k < 4; ++k) {
      const int j = Id(m, mjOBJ_JOINT, joints[k]);
      arm_qpos_[k] = m->jnt_qposadr[j];
      arm_dof_[k] = m->jnt_dofadr[j];
      arm_damping_[k] = m->dof_damping[arm_dof_[k]];
      arm_act_[k] = Id(m, mjOBJ_ACTUATOR, std::string("servo_") + joints[k]);
    }
    const char* fingers[] = {"finger_left", "finger_right"};
    for (int k = 0; k < 2; ++k) {
      const int j = Id(m, mjOBJ_JOINT, fingers[k]);
      finger_qpos_[k] = m->jnt_qposadr[j];
      finger_dof_[k] = m->jnt_dofadr[j];
      finger_act_[k] = Id(m, mjOBJ_ACTUATOR, fingers[k]);
      finger_body_[k] = Id(m, mjOBJ_BODY, fingers[k]);
    }
    arm_root_body_ = Id(m, mjOBJ_BODY, "arm_base");
  }
  const auto& objects = world_.scene().objects;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!objects[i].dynamic) continue;
    const int body = Id(m, mjOBJ_BODY, objects[i].name);
    const int joint = m->body_jntadr[body];
    dynamic_.push_back(
        {static_cast<int>(i), body, m->jnt_qposadr[joint], m->jnt_dofadr[joint]});
  }
  time_s_ = clock_.now();
  mjData* d = world_.mutable_data();
  if (has_arm_) ApplyKinematic(time_s_, false);
  mj_forward(m, d);
  published_qpos_.assign(d->qpos, d->qpos + m->nq);
  world_.Refresh(true);
  servos_.SetCommandObserver([this] { Sync(); });
}

double PhysicalCell::timestep_s() const { return world_.model()->opt.timestep; }

PhysicalCell::Setpoint PhysicalCell::SetpointAt(double t_s) const {
  Setpoint s{};
  const arm::JointAngles q = servos_.JointAnglesAt(t_s);
  s.q[0] = q.base;
  s.q[1] = q.shoulder;
  s.q[2] = q.elbow;
  s.q[3] = q.wrist;
  s.half_open = world_.scene().arm.GripperOpening(servos_.GripperAngleAt(t_s)) / 2;
  return s;
}

void PhysicalCell::ApplyKinematic(double t_s, bool with_velocity) {
  const mjModel* m = world_.model();
  mjData* d = world_.mutable_data();
  const Setpoint s = SetpointAt(t_s);
  const Setpoint next = SetpointAt(t_s + m->opt.timestep);
  for (int k = 0; k < 4; ++k) {
    d->qpos[arm_qpos_[k]] = s.q[k];
    d->qvel[arm_dof_[k]] = with_velocity ? (next.q[k] - s.q[k]) / m->opt.timestep : 0;
  }
  for (int k = 0; k < 2; ++k) {
    d->qpos[finger_qpos_[k]] = s.half_open;
    d->qvel[finger_dof_[k]] = 0;
  }
}

void PhysicalCell::Step() {
  const mjModel* m = world_.model();
  mjData* d = world_.mutable_data();
  const double dt = m->opt.timestep;
  mj_step1(m, d);
  if (has_arm_) {
    const Setpoint s = SetpointAt(time_s_);
    const Setpoint next = SetpointAt(time_s_ + dt);
    for (int k = 0; k < 4; ++k) {
      d->ctrl[arm_act_[k]] = s.q[k];
      // Gravity (and Coriolis) compensation, and the damping's velocity feed-forward: the
      // damping acts on the motion relative to the set-point's.
      d->qfrc_applied[arm_dof_[k]] =
          d->qfrc_bias[arm_dof_[k]] + arm_damping_[k] * (next.q[k] - s.q[k]) / dt;
    }
    for (int k = 0; k < 2; ++k) d->ctrl[finger_act_[k]] = s.half_open;
  }
  mj_step2(m, d);
  time_s_ += dt;
  ++steps_;
}

void PhysicalCell::StepTo(double t_s) {
  const double dt = world_.model()->opt.timestep;
  while (time_s_ + 0.5 * dt <= t_s) Step();
}

bool PhysicalCell::Quiescent() const {
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  for (const Dynamic& o : dynamic_) {
    const double* v = d->qvel + o.dof;  // free joint: linear (W), then angular (body frame)
    if (std::hypot(v[0], v[1], v[2]) > kQuietSpeed) return false;
    if (std::hypot(v[3], v[4], v[5]) > kQuietAngularSpeed) return false;
  }
  if (!has_arm_) return true;
  for (int c = 0; c < d->ncon; ++c) {
    const int b1 = m->geom_bodyid[d->contact[c].geom1];
    const int b2 = m->geom_bodyid[d->contact[c].geom2];
    if (m->body_rootid[b1] == arm_root_body_ || m->body_rootid[b2] == arm_root_body_) {
      return false;
    }
  }
  return true;
}

void PhysicalCell::Sync() {
  const double t = clock_.now();
  const double dt = world_.model()->opt.timestep;
  if (t < time_s_ + 0.5 * dt) return;
  if (!fast_path_) {
    StepTo(t);
    Publish();
    return;
  }
  const double arrival = servos_.ArrivalS();
  if (dynamic_.empty()) {
    if (arrival + kSettleS <= t) {
      if (has_arm_) ApplyKinematic(t, false);
      time_s_ = t;
      ++jumps_;
    } else {
      if (time_s_ < t - kWindowS) {
        time_s_ = t - kWindowS;
        ApplyKinematic(time_s_, true);
      }
      StepTo(t);
    }
    Publish();
    return;
  }
  while (time_s_ + 0.5 * dt <= t) {
    if (arrival + kSettleS <= time_s_ && Quiescent()) {
      // At rest: where the stepped arm settles (within 0.1 µm); objects stay.
      if (has_arm_) ApplyKinematic(time_s_, false);
      time_s_ = t;
      ++jumps_;
      break;
    }
    for (int k = 0; k < kCheckEvery && time_s_ + 0.5 * dt <= t; ++k) Step();
  }
  Publish();
}

void PhysicalCell::Publish() {
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  double moved = 0;
  for (int i = 0; i < m->nq; ++i) {
    moved = std::max(moved, std::abs(d->qpos[i] - published_qpos_[static_cast<std::size_t>(i)]));
  }
  const bool changed = moved > kPublishTolerance;
  if (changed) {
    published_qpos_.assign(d->qpos, d->qpos + m->nq);
    ++version_;
  }
  world_.Refresh(changed);
}

arm::JointAngles PhysicalCell::JointAngles() const {
  arm::JointAngles q;
  if (!has_arm_) return q;
  const double* qpos = world_.data()->qpos;
  q.base = qpos[arm_qpos_[0]];
  q.shoulder = qpos[arm_qpos_[1]];
  q.elbow = qpos[arm_qpos_[2]];
  q.wrist = qpos[arm_qpos_[3]];
  return q;
}

double PhysicalCell::GripperOpening() const {
  if (!has_arm_) return 0;
  const double* qpos = world_.data()->qpos;
  return qpos[finger_qpos_[0]] + qpos[finger_qpos_[1]];
}

std::vector<ObjectState> PhysicalCell::Objects() {
  const mjModel* m = world_.model();
  mjData* d = world_.mutable_data();
  // Contacts of the current state.
  mj_fwdPosition(m, d);
  const auto& objects = world_.scene().objects;
  std::vector<ObjectState> out;
  for (const SceneObject& o : objects) {
    ObjectState s;
    s.name = o.name;
    s.X_WO = common::MakeTransform(o.R_WO, o.position_W);
    out.push_back(s);
  }
  for (const Dynamic& o : dynamic_) {
    ObjectState& s = out[static_cast<std::size_t>(o.object)];
    s.dynamic = true;
    const double* p = d->xpos + 3 * o.body;
    const double* q = d->xquat + 4 * o.body;
    const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    s.X_WO = common::MakeTransform(quat.toRotationMatrix(), Vector3(p[0], p[1], p[2]));
    s.v_WO = Vector3(d->qvel[o.dof], d->qvel[o.dof + 1], d->qvel[o.dof + 2]);
    for (int c = 0; c < d->ncon; ++c) {
      const int b1 = m->geom_bodyid[d->contact[c].geom1];
      const int b2 = m->geom_bodyid[d->contact[c].geom2];
      if (b1 != o.body && b2 != o.body) continue;
      const int other = b1 == o.body ? b2 : b1;
      if (other == finger_body_[0]) s.touches_left_finger = true;
      if (other == finger_body_[1]) s.touches_right_finger = true;
      if (has_arm_ && m->body_rootid[other] == arm_root_body_) s.touches_arm = true;
    }
  }
  return out;
}

}  // namespace tofarm::sim
