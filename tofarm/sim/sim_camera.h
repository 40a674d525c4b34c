#pragma once
/// The simulated SR4000 behind the tof::Camera interface: the ToF sensor simulator
/// (tof_sensor.h) looking at the MuJoCo world with the arm where its simulated servos hold it
/// at the moment of capture, its raw captures processed by the same tof::Demodulate as a real
/// camera's. Frames are stamped with, and advance, the simulated clock.

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "tofarm/sim/physical_cell.h"
#include "tofarm/sim/servo_model.h"
#include "tofarm/sim/tof_sensor.h"
#include "tofarm/sim/world.h"
#include "tofarm/tof/amcw.h"
#include "tofarm/tof/camera.h"
#include "tofarm/tof/frame_averager.h"

namespace tofarm::sim {

class SimCamera final : public tof::Camera {
 public:
  /// A camera at the scene's pose X_WC. `world`, `servos` and `clock` must outlive it.
  /// Throws std::invalid_argument when the scene's sensor settings are invalid.
  SimCamera(World& world, const SimServoController& servos, SimClock& clock,
            const SceneCamera& camera, std::uint64_t seed);
  /// A camera that renders the physical cell's state at the time of each frame (it calls
  /// PhysicalCell::Sync first and re-renders when the cell's state_version changed).
  /// `cell`, `world`, `servos` and `clock` must outlive it.
  SimCamera(PhysicalCell& cell, World& world, const SimServoController& servos, SimClock& clock,
            const SceneCamera& camera, std::uint64_t seed);
  // Not copyable or movable: the averager refers to this camera's own sensor.
  SimCamera(const SimCamera&) = delete;
  SimCamera& operator=(const SimCamera&) = delete;

  const tof::CameraModel& model() const override { return sensor_.camera(); }
  /// One processed frame at the current simulated time; advances the clock by one frame
  /// period. Re-casts the scene's rays only when the arm has moved since the last render.
  tof::Frame Capture() override;
  /// `n` consecutive frames averaged as tof::AverageFrames defines it (mean, sample standard
  /// deviations, counts, flags; the timestamp is the frames' mean), accumulated frame by
  /// frame; while the arm is still, every frame reuses one ray cast. Throws
  /// std::invalid_argument when n < 1.
  tof::Frame CaptureAveraged(int n) override;
  /// The sensor's integration time, ms (the scene's `integration_time_ms` until set).
  std::optional<double> integration_time_ms() const override {
    return sensor_.config().integration_time_ms;
  }
  /// As the SR4000's SR_SetIntegrationTime: `integration_time_ms` rounded to 0.3 ms +
  /// n × 0.1 ms; the following frames integrate that long (and the frame period follows).
  /// Throws std::invalid_argument naming the value outside 0.3–25.8 ms.
  double SetIntegrationTime(double integration_time_ms) override;
  /// The raw captures of one frame (as Capture, without processing).
  tof::RawCaptures CaptureRaw();

  /// The current displacement of each scene object by its mount vibration (m, in W, by
  /// index in Scene::objects; SceneObject::vibration_um), zero for still ones.
  const std::vector<common::Vector3>& object_offsets_W() const { return object_offsets_W_; }

  /// Time between frames, s: four captures of the integration time plus a 4 ms read-out,
  /// and at most 50 frames/s.
  double frame_period_s() const;
  /// The camera's pose in W.
  const common::RigidTransform& X_WC() const { return X_WC_; }
  TofSensor& sensor() { return sensor_; }
  /// How many times the scene has been ray-cast so far.
  int render_count() const { return render_count_; }

 private:
  /// Renders if the arm's pose differs from the rendered one or the objects moved.
  void Update();
  /// Advances the objects' mount vibration to `time_s` (the first call draws the stationary
  /// state) and returns their displacements.
  const std::vector<common::Vector3>& AdvanceVibration(double time_s);
  /// Places the vibrating objects at `offset_W` (they are rendered at the next Update).
  void MoveObjects(const std::vector<common::Vector3>& offset_W);
  /// Capture into an existing frame (reusing its buffers).
  void CaptureInto(tof::Frame& frame, tof::DemodulateOutput what = tof::DemodulateOutput::kAll);

  World& world_;
  const SimServoController& servos_;
  SimClock& clock_;
  common::RigidTransform X_WC_;
  TofSensor sensor_;
  tof::RawCaptures raw_;
  tof::Frame scratch_;
  // CaptureAveraged's running sums, kept between calls so that their memory is reused
  // (made at the first call; it refers to sensor_'s camera model).
  std::optional<tof::FrameAverager> averager_;
  std::optional<std::pair<arm::JointAngles, double>> rendered_pose_;
  PhysicalCell* cell_ = nullptr;
  long rendered_version_ = -1;
  int render_count_ = 0;
  // Mount vibration (empty when no object vibrates: then no random number is drawn).
  std::vector<std::size_t> vibrating_;               // indices into Scene::objects
  std::vector<common::Vector3> vibration_state_W_;   // per vibrating object, m
  std::vector<common::Vector3> object_offsets_W_;    // per scene object, m
  double vibration_time_s_ = 0;
  bool vibration_started_ = false;
  bool objects_moved_ = false;
  bool hold_objects_ = false;  // CaptureAveraged: the capture's mean displacement is held
  std::mt19937_64 vibration_rng_;
};

}  // namespace tofarm::sim
