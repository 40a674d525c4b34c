// Faults injected into a simulated calibration run (issue #15): the camera returns a frame of
// NaN, fails a capture (a time-out, a dropped frame) once, twice, or for good; a target is
// hidden for one pose. Each run either skips the pose with its reason and still passes the
// gates, or stops the arm and throws: never an accepted calibration that fails a gate.
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "tofarm/calib/procedure.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/studies/simulated_calibration.h"

namespace tofarm::studies {
namespace {

/// The simulated camera with a fault chosen per capture (0-based index of CaptureAveraged).
class FaultyCamera final : public tof::Camera {
 public:
  enum class Fault { kNone, kNanFrame, kTimeout };
  FaultyCamera(tof::Camera& inner, std::function<Fault(int)> fault)
      : inner_(inner), fault_(std::move(fault)) {}
  const tof::CameraModel& model() const override { return inner_.model(); }
  tof::Frame Capture() override { return inner_.Capture(); }
  tof::Frame CaptureAveraged(int n) override {
    const Fault f = fault_(captures_++);
    if (f == Fault::kTimeout) throw std::runtime_error("SR4000: acquire timed out after 2 s");
    tof::Frame frame = inner_.CaptureAveraged(n);
    if (f == Fault::kNanFrame) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      for (auto* v : {&frame.x, &frame.y, &frame.z, &frame.distance, &frame.amplitude}) {
        for (float& x : *v) x = nan;
      }
      for (auto& flag : frame.flags) flag = 0;
    }
    return frame;
  }
  int captures() const { return captures_; }

 private:
  tof::Camera& inner_;
  std::function<Fault(int)> fault_;
  int captures_ = 0;
};

/// Forwards to the simulated controller and counts the STOPs sent.
class CountingController final : public control::ServoController {
 public:
  explicit CountingController(control::ServoController& inner) : inner_(inner) {}
  void Move(const std::vector<control::ChannelPulse>& p, double t) override { inner_.Move(p, t); }
  void Stop(const std::vector<int>& channels) override {
    ++stops_;
    inner_.Stop(channels);
  }
  bool WaitUntilDone(double timeout_s) override { return inner_.WaitUntilDone(timeout_s); }
  void Sleep(double duration_s) override { inner_.Sleep(duration_s); }
  double Now() const override { return inner_.Now(); }
  int stops() const { return stops_; }

 private:
  control::ServoController& inner_;
  int stops_ = 0;
};

using Fault = FaultyCamera::Fault;

struct FaultRun {
  calib::CalibrationRun run;
  std::vector<std::string> skipped_in_progress;
  int stops = 0;
};

FaultRun RunWithFaults(const std::function<Fault(int)>& fault, calib::FindTargetsFn find = {}) {
  sim::Simulation simulation(sim::DefaultScene());
  FaultyCamera camera(simulation.camera(), fault);
  CountingController controller(simulation.controller());
  const arm::ArmModel nominal = arm::Al5dPreset();
  if (!find) find = calib::MakeTargetFinder(camera.model(), nominal);
  FaultRun out;
  const calib::ProgressFn progress = [&](const calib::ProcedureProgress& p) {
    if (!p.skipped.empty()) out.skipped_in_progress.push_back(p.skipped);
  };
  out.run = calib::Calibrate(controller, camera, nominal, find, {}, {}, progress);
  out.stops = controller.stops();
  return out;
}

void ExpectAcceptedAndGated(const calib::CalibrationRun& run) {
  EXPECT_TRUE(run.estimate.accepted)
      << (run.estimate.refusals.empty() ? "" : run.estimate.refusals[0]);
  EXPECT_EQ(run.estimate.accepted, run.estimate.refusals.empty());
}

TEST(ProcedureFaultTest, NanFrameAtOnePoseIsSkippedWithItsReason) {
  const FaultRun r = RunWithFaults([](int k) { return k == 9 ? Fault::kNanFrame : Fault::kNone; });
  ASSERT_EQ(r.run.procedure.skipped.size(), 1u);
  EXPECT_EQ(r.run.procedure.skipped[0], "pose 10: the frame has no valid pixel");
  EXPECT_EQ(r.skipped_in_progress, std::vector<std::string>{"the frame has no valid pixel"});
  ExpectAcceptedAndGated(r.run);
}

TEST(ProcedureFaultTest, CameraFailingOnceIsTriedAgain) {
  const FaultRun r = RunWithFaults([](int k) { return k == 4 ? Fault::kTimeout : Fault::kNone; });
  EXPECT_TRUE(r.run.procedure.skipped.empty());
  ExpectAcceptedAndGated(r.run);
}

TEST(ProcedureFaultTest, CameraFailingTwiceSkipsThePose) {
  // Captures 20 and 21 (its retry) fail: poses 1-20 took captures 0-19, so pose 21 is lost.
  const FaultRun r = RunWithFaults([](int k) { return k == 20 || k == 21 ? Fault::kTimeout : Fault::kNone; });
  ASSERT_EQ(r.run.procedure.skipped.size(), 1u);
  EXPECT_EQ(r.run.procedure.skipped[0],
            "pose 21: the camera failed twice (SR4000: acquire timed out after 2 s)");
  ExpectAcceptedAndGated(r.run);
}

TEST(ProcedureFaultTest, CameraGoneStopsTheArmAndGivesUp) {
  sim::Simulation simulation(sim::DefaultScene());
  FaultyCamera camera(simulation.camera(), [](int k) { return k >= 6 ? Fault::kTimeout : Fault::kNone; });
  CountingController controller(simulation.controller());
  const arm::ArmModel nominal = arm::Al5dPreset();
  try {
    calib::Calibrate(controller, camera, nominal, calib::MakeTargetFinder(camera.model(), nominal),
                     {}, {});
    FAIL() << "a camera that no longer answers must end the run";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the camera failed at 3 poses in a row (SR4000: acquire "
                                         "timed out after 2 s); the arm was stopped"),
              std::string::npos)
        << e.what();
  }
  EXPECT_GE(controller.stops(), 1);
  EXPECT_EQ(camera.captures(), 6 + 3 * 2);  // three poses, each tried twice
}

TEST(ProcedureFaultTest, TargetHiddenForOnePoseIsCountedAndTolerated) {
  sim::Simulation simulation(sim::DefaultScene());
  const arm::ArmModel nominal = arm::Al5dPreset();
  const calib::FindTargetsFn real = calib::MakeTargetFinder(simulation.camera().model(), nominal);
  int pose = 0;
  const calib::FindTargetsFn hide_one = [&](const tof::Frame& frame,
                                            const std::optional<std::vector<common::Vector3>>& p) {
    calib::FoundPositions found = real(frame, p);
    if (pose++ == 15) found.p_CT[static_cast<int>(arm::Target::kElbow)].reset();
    return found;
  };
  const FaultRun r = RunWithFaults([](int) { return Fault::kNone; }, hide_one);
  EXPECT_TRUE(r.run.procedure.skipped.empty());
  // One more than without the hidden target: the finder may itself leave a target out of a
  // pose (on this run the shape test flags one whole disc of 22 pixels, docs/targets.md).
  const FaultRun plain = RunWithFaults([](int) { return Fault::kNone; }, real);
  EXPECT_EQ(r.run.estimate.calibration.procedure.poses_missing_targets,
            plain.run.estimate.calibration.procedure.poses_missing_targets + 1);
  ExpectAcceptedAndGated(r.run);
}

}  // namespace
}  // namespace tofarm::studies
