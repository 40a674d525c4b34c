#include "tofarm/motion/goto.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "tofarm/common/units.h"
#include "tofarm/targets/disc_visibility.h"
#include "tofarm/targets/exposure.h"

namespace tofarm::motion {
namespace {

using common::Vector3;

constexpr int kGripper = static_cast<int>(arm::Joint::kGripper);

std::string Mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f mm", m * 1e3);
  return buf;
}

// The SSC-32 executes whole microseconds, so send whole ones, checked as such. Of the 16
// choices of the whole µs below or above each positioning joint's exact pulse, the one whose
// tool centre point (by the arm's maps) lies nearest p_BE that the joint commander accepts.
// Rounding each joint alone leaves up to 0.5 µs a joint (1 µs of the shoulder is about 0.09°,
// 0.45 mm at 300 mm); the choice partly cancels it (0.237 → 0.157 mm RMS on 200 random AL5D
// targets, goto_test). The gripper's pitch moves by at most 1 µs of three joints (about
// 0.3°). nullopt (with the first refusal in *refused) when the commander accepts none.
std::optional<arm::PulseWidths> WholePulses(const arm::ArmModel& arm, const arm::PulseWidths& exact,
                                            const Vector3& p_BE, double gripper_us, double approach_us,
                                            std::string* refused) {
  constexpr int kPositioning = 4;  // base, shoulder, elbow, wrist
  std::array<std::pair<double, arm::PulseWidths>, 1 << kPositioning> choices;
  for (int bits = 0; bits < (1 << kPositioning); ++bits) {
    arm::PulseWidths p = exact;
    for (int j = 0; j < kPositioning; ++j) p[j] = (bits >> j & 1) ? std::ceil(exact[j]) : std::floor(exact[j]);
    p[kGripper] = gripper_us;
    const Vector3 tcp = arm::ForwardKinematics(arm.geometry, arm::AnglesFromPulses(arm, p)).tcp;
    choices[bits] = {(tcp - p_BE).squaredNorm(), p};
  }
  // Stable: among equal errors (a joint's exact pulse already whole) the earlier choice.
  std::stable_sort(choices.begin(), choices.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (int k = 0; k < static_cast<int>(choices.size()); ++k) {
    if (k > 0 && choices[k].second == choices[k - 1].second) continue;
    if (const auto r = control::CheckApproach(arm, choices[k].second, approach_us)) {
      if (refused->empty()) *refused = r->message();
      continue;
    }
    return choices[k].second;
  }
  return std::nullopt;
}

std::optional<arm::PulseWidths> SolveAtPitch(const arm::ArmModel& arm, double approach_us,
                                             const Vector3& p_BE, double pitch, double gripper_us,
                                             double base_on_axis, std::string* reason) {
  arm::IkOptions options;
  options.check_all_candidates = true;
  options.base_on_axis = base_on_axis;
  const arm::IkResult ik = arm::SolveIk(arm, p_BE, pitch, options);
  std::string refused;
  for (const arm::IkSolution& c : ik.candidates) {
    if (!c.pulses) continue;
    if (auto p = WholePulses(arm, *c.pulses, p_BE, gripper_us, approach_us, &refused)) return p;
  }
  if (reason) *reason = ik.reachable || !refused.empty() ? "refused by the joint commander: " + refused : ik.reason;
  return std::nullopt;
}

// The targets' predicted positions in C for `pulses`, in arm::Target order.
std::vector<Vector3> PredictedTargets(const CalibratedArm& cal, const arm::PulseWidths& pulses) {
  std::vector<Vector3> out;
  for (const arm::Target t : arm::kAllTargets) {
    if (const auto p = arm::PredictTarget(cal.arm, cal.X_CB, pulses, t)) out.push_back(*p);
  }
  return out;
}

}  // namespace

void GotoConfig::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("GotoConfig." + what); };
  if (correction_rounds < 0 || correction_rounds > 100) fail("correction_rounds must be in [0, 100]");
  if (!(correction_stop >= 0 && std::isfinite(correction_stop))) fail("correction_stop must be >= 0");
  if (!(significance >= 0 && std::isfinite(significance))) fail("significance must be >= 0");
  if (frames_per_capture < 1 || frames_per_capture > 10000) fail("frames_per_capture must be in [1, 10000]");
  if (!(settle_s >= 0 && settle_s <= 60)) fail("settle_s must be in [0, 60] s");
  if (move_time_s && !(*move_time_s >= 0 && *move_time_s <= 65.535)) fail("move_time_s must be in [0, 65.535] s");
  if (!(min_pixel_ratio > 0 && max_pixel_ratio > min_pixel_ratio)) fail("pixel ratios must be 0 < min < max");
  if (!(max_nan_fraction >= 0 && max_nan_fraction <= 1)) fail("max_nan_fraction must be in [0, 1]");
  if (!(max_prediction_distance > 0)) fail("max_prediction_distance must be > 0");
  if (!(max_disagreement > 0)) fail("max_disagreement must be > 0");
  if (!(min_predicted_visible >= 0 && min_predicted_visible <= 1)) fail("min_predicted_visible must be in [0, 1]");
  try {
    visibility.Validate();
  } catch (const std::invalid_argument& e) {
    fail(std::string("visibility: ") + e.what());
  }
  if (!(real_move_s >= 0) || !(real_frame_rate_hz > 0)) fail("real_move_s >= 0 and real_frame_rate_hz > 0");
}

std::optional<arm::PulseWidths> SolvePose(const arm::ArmModel& arm, double approach_us,
                                          const Vector3& p_BE, std::optional<double> pitch,
                                          double gripper_us, double base_on_axis,
                                          double* pitch_used, std::string* reason) {
  if (!p_BE.allFinite() || (pitch && !std::isfinite(*pitch))) {
    if (reason) *reason = "the target or the pitch is not a finite number";
    return std::nullopt;
  }
  if (pitch) {
    auto p = SolveAtPitch(arm, approach_us, p_BE, *pitch, gripper_us, base_on_axis, reason);
    if (p && pitch_used) *pitch_used = *pitch;
    return p;
  }
  std::string first_reason;
  for (int k = 0; k <= 36; ++k) {
    // 0, −5, +5, −10, +10, … ±90°: the gripper as level as the target allows.
    const double deg = (k % 2 == 1 ? -1.0 : 1.0) * 5.0 * ((k + 1) / 2);
    std::string why;
    if (auto p = SolveAtPitch(arm, approach_us, p_BE, common::DegToRad(deg), gripper_us, base_on_axis, &why)) {
      if (pitch_used) *pitch_used = common::DegToRad(deg);
      return p;
    }
    if (k == 0) first_reason = why;
  }
  if (reason) *reason = "no gripper pitch from -90° to 90° reaches it; at 0°: " + first_reason;
  return std::nullopt;
}

bool TrustedToolDisc(const targets::TargetObservation& o, const Vector3& predicted_C,
                     const Vector3& normal_C, double diameter, const tof::CameraModel& camera,
                     const GotoConfig& config, std::string* why) {
  auto refuse = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (!o.has_position) return refuse("the tool disc has no valid 3D pixel");
  const double off = (o.p_C - predicted_C).norm();
  if (off > config.max_prediction_distance) {
    return refuse("the tool disc is " + Mm(off) + " from where the calibration predicts it");
  }
  // Projected area of a disc of this diameter at the predicted place and orientation.
  const double z = predicted_C.z();
  const double cos_view = std::abs(normal_C.normalized().dot(predicted_C.normalized()));
  const double r = 0.5 * diameter;
  const double expected = common::kPi * r * r * cos_view * camera.intrinsics().fx * camera.intrinsics().fy / (z * z);
  const double ratio = o.pixels / std::max(expected, 1e-9);
  if (ratio < config.min_pixel_ratio || ratio > config.max_pixel_ratio) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the tool disc shows %d pixels where a whole disc would show %.1f (ratio %.2f; "
                  "partly hidden or merged)",
                  o.pixels, expected, ratio);
    return refuse(buf);
  }
  if (o.nan_pixels > config.max_nan_fraction * o.pixels) {
    return refuse("the tool disc has " + std::to_string(o.nan_pixels) + " of " + std::to_string(o.pixels) +
                  " pixels saturated or invalid");
  }
  return true;
}

GotoResult Goto(control::JointCommander& commander, tof::Camera* camera, const CalibratedArm& cal,
                const Vector3& p_CE, std::optional<double> pitch, const GotoConfig& config) {
  config.Validate();
  GotoResult result;
  result.target_C = p_CE;
  const common::RigidTransform X_BC = cal.X_CB.inverse();
  const double approach_us = commander.config().approach_us;
  const auto& last = commander.last_sent();
  const double gripper_us = last ? (*last)[kGripper] : arm::kNeutralPulseUs;
  const double base_on_axis = last ? arm::AnglesFromPulses(cal.arm, *last).base : 0.0;
  const int moves_before = commander.moves();

  Vector3 goal = p_CE;
  double pitch_used = 0;
  std::optional<arm::PulseWidths> pulses =
      SolvePose(cal.arm, approach_us, X_BC * goal, pitch, gripper_us, base_on_axis, &pitch_used, &result.reason);
  if (!pulses) return result;
  result.reachable = true;
  result.pitch = pitch_used;

  std::optional<targets::TargetFinder> finder;
  if (camera) {
    targets::TargetFinderConfig fc;
    fc.identification.separations.shoulder_elbow = cal.arm.geometry.shoulder_elbow;
    fc.identification.separations.elbow_wrist = cal.arm.geometry.elbow_wrist;
    fc.identification.separations.wrist_tool = cal.arm.geometry.tool_target;
    fc.centroid.modulation_frequency_hz = camera->model().config().modulation_frequency_hz;
    fc.centroid.two_surface_background = config.two_surface_background;
    finder.emplace(camera->model(), fc);
  } else {
    result.note = "no camera: one open-loop move, no correction";
  }
  if (camera && !cal.arm.geometry.tool_target) {
    result.note = "the arm has no tool target: one open-loop move, no correction";
    finder.reset();
  }

  for (int round = 0;; ++round) {
    commander.Approach(*pulses, config.move_time_s);
    commander.Settle(config.settle_s);
    GotoIteration it;
    it.pulses = *pulses;
    it.goal_C = goal;
    result.pulses = *pulses;
    std::optional<Vector3> error_C;     // tool target: measured − predicted
    std::optional<Vector3> residual_C;  // measured tool centre point − target
    if (finder) {
      if (config.choose_integration_time) targets::ChooseIntegrationTime(*camera, *finder);
      result.integration_time_ms = camera->integration_time_ms().value_or(result.integration_time_ms);
      const tof::Frame frame = camera->CaptureAveraged(config.frames_per_capture);
      ++result.captures;
      const std::vector<Vector3> predicted = PredictedTargets(cal, *pulses);
      // The camera's measurements corrected by the calibration's range-error model.
      // What the calibration predicts of the discs' visibility at this pose (the arm's parts in
      // front of them), when the arm's shape is given.
      std::optional<std::vector<double>> visible;
      if (config.arm_shape) {
        visible = targets::PredictDiscVisibility(cal.arm, *config.arm_shape, *pulses, cal.X_CB, config.visibility);
      }
      const double tool_visible = visible && visible->size() > static_cast<std::size_t>(arm::Target::kTool)
                                      ? (*visible)[static_cast<std::size_t>(arm::Target::kTool)]
                                      : std::numeric_limits<double>::quiet_NaN();
      targets::FoundTargets found = finder->Find(frame, predicted, visible);
      if (cal.range_correction.active()) {
        for (auto& t : found.targets) {
          if (t.observation.has_position) t.observation.p_C = cal.range_correction.Correct(t.observation.p_C);
        }
      }
      const Vector3& tool_pred = predicted[static_cast<int>(arm::Target::kTool)];
      const targets::TargetObservation* tool = nullptr;
      for (const auto& t : found.targets) {
        if (t.name == arm::Target::kTool) tool = &t.observation;
      }
      if (!tool) {
        // Not named (e.g. another disc missing): the observation nearest the prediction.
        double best = config.max_prediction_distance;
        for (const auto& t : found.targets) {
          if (t.observation.has_position && (t.observation.p_C - tool_pred).norm() < best) {
            best = (t.observation.p_C - tool_pred).norm();
            tool = &t.observation;
          }
        }
      }
      // The wrist target, a cross-check: a pose error moves it with the tool target (within
      // the wrist joint's share), a measurement error of the tool disc does not.
      const Vector3& wrist_pred = predicted[static_cast<int>(arm::Target::kWrist)];
      const targets::TargetObservation* wrist = nullptr;
      for (const auto& t : found.targets) {
        if (t.name == arm::Target::kWrist && t.observation.has_position &&
            (t.observation.p_C - wrist_pred).norm() < config.max_prediction_distance) {
          wrist = &t.observation;
        }
      }
      const double base = arm::AnglesFromPulses(cal.arm, *pulses).base;
      const Vector3 normal_C = cal.X_CB.linear() * Vector3(-std::sin(base), std::cos(base), 0);
      std::string why;
      if (!tool) {
        it.note = "no tool disc found near its predicted position";
      } else if (tool_visible < config.min_predicted_visible) {
        char note[120];
        std::snprintf(note, sizeof note, "tool disc not used: the arm's model predicts %.0f %% of its face visible",
                      100 * tool_visible);
        it.note = note;
      } else if (!TrustedToolDisc(*tool, tool_pred, normal_C, cal.arm.geometry.target_diameter,
                                  camera->model(), config, &why)) {
        it.note = "tool disc not used: " + why;
      } else {
        error_C = tool->p_C - tool_pred;
        const arm::ArmPoints p_B =
            arm::ForwardKinematics(cal.arm.geometry, arm::AnglesFromPulses(cal.arm, *pulses));
        it.measured_tcp_C = cal.X_CB * p_B.tcp + *error_C;
        residual_C = *it.measured_tcp_C - p_CE;
        it.correction = residual_C->norm();
        const double noise = std::sqrt(tool->sigma_C.squaredNorm() + cal.residual_rms * cal.residual_rms);
        it.significant = std::max(config.correction_stop, config.significance * noise);
        if (wrist) {
          const Vector3 wrist_error_C = wrist->p_C - wrist_pred;
          it.disagreement = (*error_C - wrist_error_C).norm();
          if (*it.disagreement > config.max_disagreement && *it.correction >= *it.significant) {
            it.note = "correction not applied: the tool and wrist targets disagree by " + Mm(*it.disagreement) +
                      " (a measurement error of the tool disc, not a pose error)";
            residual_C.reset();
          }
        }
      }
    } else if (camera == nullptr) {
      it.note = "no camera";
    }
    result.iterations.push_back(it);
    if (round >= config.correction_rounds || !residual_C || residual_C->norm() < *it.significant) break;
    // The model's error at this pose (measured − predicted) is what the next goal must
    // absorb: aim where the measured tool centre point would then land on the target.
    const Vector3 next_goal = goal - *residual_C;
    std::string why;
    auto next = SolvePose(cal.arm, approach_us, X_BC * next_goal, pitch_used, gripper_us, base_on_axis,
                          nullptr, &why);
    if (!next) {
      result.note = "correction stopped: the corrected goal is " + why;
      break;
    }
    goal = next_goal;
    pulses = next;
  }
  const arm::ArmPoints final_B =
      arm::ForwardKinematics(cal.arm.geometry, arm::AnglesFromPulses(cal.arm, result.pulses));
  result.predicted_tcp_C = cal.X_CB * final_B.tcp;
  result.moves = commander.moves() - moves_before;
  result.real_hardware_s = result.moves * config.real_move_s +
                           result.captures * config.frames_per_capture / config.real_frame_rate_hz;
  return result;
}

}  // namespace tofarm::motion
