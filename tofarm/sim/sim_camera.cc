#include "tofarm/sim/sim_camera.h"

#include <algorithm>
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
      sensor_(tof::CameraModel(camera.model), camera.sensor, seed) {
  world_.SetViewpoint(X_WC_, sensor_.camera());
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
  if (cell_) {
    cell_->Sync();
    if (cell_->state_version() == rendered_version_) return;
    sensor_.Render(world_, X_WC_);
    rendered_version_ = cell_->state_version();
    ++render_count_;
    return;
  }
  const arm::JointAngles q = servos_.JointAnglesNow();
  const double gripper = servos_.GripperAngleNow();
  if (rendered_pose_ && SamePose(rendered_pose_->first, q) && rendered_pose_->second == gripper) {
    return;
  }
  world_.SetJoints(q, gripper);
  sensor_.Render(world_, X_WC_);
  rendered_pose_ = std::make_pair(q, gripper);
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
  for (int k = 0; k < n; ++k) {
    CaptureInto(scratch_, tof::DemodulateOutput::kNoCartesian);
    averager_->Add(scratch_);
  }
  return averager_->Result(model().width(), model().height());
}

}  // namespace tofarm::sim
