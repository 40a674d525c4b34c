#include "tofarm/sim/sim_camera.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "tofarm/tof/amcw.h"

namespace tofarm::sim {
namespace {

constexpr double kReadoutS = 0.004;
constexpr double kMinFramePeriodS = 1.0 / 50;

bool SamePose(const arm::JointAngles& a, const arm::JointAngles& b) {
  return a.base == b.base && a.shoulder == b.shoulder && a.elbow == b.elbow && a.wrist == b.wrist;
}

}  // namespace

SimCamera::SimCamera(World& world, const SimServoController& servos, SimClock& clock,
                     const SceneCamera& camera, std::uint64_t seed)
    : world_(world),
      servos_(servos),
      clock_(clock),
      X_WC_(camera.X_WC()),
      sensor_(tof::CameraModel(camera.model), camera.sensor, seed),
      vibration_rng_(seed ^ 0x9e3779b97f4a7c15ULL) {
  world_.SetViewpoint(X_WC_, sensor_.camera());
  const std::vector<SceneObject>& objects = world_.scene().objects;
  object_offsets_W_.assign(objects.size(), common::Vector3::Zero());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!objects[i].dynamic && objects[i].vibration_um > 0) vibrating_.push_back(i);
  }
  vibration_state_W_.assign(vibrating_.size(), common::Vector3::Zero());
}

const std::vector<common::Vector3>& SimCamera::AdvanceVibration(double time_s) {
  const std::vector<SceneObject>& objects = world_.scene().objects;
  std::normal_distribution<double> normal;
  for (std::size_t k = 0; k < vibrating_.size(); ++k) {
    const SceneObject& o = objects[vibrating_[k]];
    const double sigma = o.vibration_um * 1e-6;
    common::Vector3& x = vibration_state_W_[k];
    if (!vibration_started_) {
      for (int a = 0; a < 3; ++a) x[a] = sigma * normal(vibration_rng_);
    } else {
      const double dt = std::max(time_s - vibration_time_s_, 0.0);
      const double rho = std::exp(-dt / o.vibration_correlation_time_s);
      const double keep = std::sqrt(std::max(1 - rho * rho, 0.0));
      for (int a = 0; a < 3; ++a) x[a] = rho * x[a] + keep * sigma * normal(vibration_rng_);
    }
  }
  vibration_started_ = true;
  vibration_time_s_ = time_s;
  return vibration_state_W_;
}

void SimCamera::MoveObjects(const std::vector<common::Vector3>& offset_W) {
  for (std::size_t k = 0; k < vibrating_.size(); ++k) object_offsets_W_[vibrating_[k]] = offset_W[k];
  world_.SetObjectOffsets(object_offsets_W_);
  objects_moved_ = true;
}

SimCamera::SimCamera(PhysicalCell& cell, World& world, const SimServoController& servos,
                     SimClock& clock, const SceneCamera& camera, std::uint64_t seed)
    : SimCamera(world, servos, clock, camera, seed) {
  cell_ = &cell;
}

double SimCamera::frame_period_s() const {
  return std::max(kMinFramePeriodS, 4 * sensor_.config().integration_time() + kReadoutS);
}

double SimCamera::SetIntegrationTime(double integration_time_ms) {
  const double t = tof::Sr4000IntegrationTimeMs(tof::Sr4000IntegrationTimeByte(integration_time_ms));
  sensor_.SetIntegrationTime(t);
  return t;
}

void SimCamera::Update() {
  if (!vibrating_.empty() && !hold_objects_) MoveObjects(AdvanceVibration(clock_.now()));
  if (cell_) {
    cell_->Sync();
    if (cell_->state_version() == rendered_version_ && !objects_moved_) return;
    sensor_.Render(world_, X_WC_);
    rendered_version_ = cell_->state_version();
    objects_moved_ = false;
    ++render_count_;
    return;
  }
  const arm::JointAngles q = servos_.JointAnglesNow();
  const double gripper = servos_.GripperAngleNow();
  if (rendered_pose_ && SamePose(rendered_pose_->first, q) && rendered_pose_->second == gripper &&
      !objects_moved_) {
    return;
  }
  world_.SetJoints(q, gripper);
  sensor_.Render(world_, X_WC_);
  rendered_pose_ = std::make_pair(q, gripper);
  objects_moved_ = false;
  ++render_count_;
}

tof::RawCaptures SimCamera::CaptureRaw() {
  const double t = clock_.now();
  Update();
  tof::RawCaptures raw;
  sensor_.Capture(raw, t);
  clock_.Advance(frame_period_s());
  return raw;
}

void SimCamera::CaptureInto(tof::Frame& frame, tof::DemodulateOutput what) {
  const double t = clock_.now();
  Update();
  sensor_.Capture(raw_, t);
  tof::Demodulate(raw_, sensor_.camera(), frame, what);
  frame.timestamp_s = t;
  clock_.Advance(frame_period_s());
}

tof::Frame SimCamera::Capture() {
  tof::Frame frame;
  CaptureInto(frame);
  return frame;
}

tof::Frame SimCamera::CaptureAveraged(int n) {
  if (n < 1) throw std::invalid_argument("CaptureAveraged: the frame count must be >= 1");
  // x, y, z follow from the mean range along the rays: the frames need none.
  if (!averager_) {
    averager_.emplace(sensor_.camera());
  } else {
    averager_->Reset();
  }
  if (!vibrating_.empty()) {
    // The objects' mean displacement over the n frames, held for all of them: one render
    // instead of n. A centroid follows a sub-pixel shift linearly, so the capture's mean
    // centre is that of the mean displacement; the blur within a capture is left out.
    std::vector<common::Vector3> mean(vibrating_.size(), common::Vector3::Zero());
    for (int k = 0; k < n; ++k) {
      const std::vector<common::Vector3>& x = AdvanceVibration(clock_.now() + k * frame_period_s());
      for (std::size_t j = 0; j < mean.size(); ++j) mean[j] += x[j] / n;
    }
    MoveObjects(mean);
    hold_objects_ = true;
  }
  for (int k = 0; k < n; ++k) {
    CaptureInto(scratch_, tof::DemodulateOutput::kNoCartesian);
    averager_->Add(scratch_);
  }
  hold_objects_ = false;
  return averager_->Result(model().width(), model().height());
}

}  // namespace tofarm::sim
