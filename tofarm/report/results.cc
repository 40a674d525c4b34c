#include "tofarm/report/results.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "tofarm/arm/kinematics.h"
#include "tofarm/tof/frame_images.h"
#include "tofarm/tof/png_image.h"

namespace tofarm::report {
namespace {

using common::Json;
using common::Vector3;

Json Mm(const Vector3& p_m) { return Json(Json::Array{p_m.x() * 1e3, p_m.y() * 1e3, p_m.z() * 1e3}); }
Json Plain(const Vector3& v) { return Json(Json::Array{v.x(), v.y(), v.z()}); }
// A rotation matrix as three rows.
Json RotationRows(const common::Matrix3& R) {
  Json rows = Json::MakeArray();
  for (int i = 0; i < 3; ++i) rows.Push(Json(Json::Array{R(i, 0), R(i, 1), R(i, 2)}));
  return rows;
}

std::string Base64(const std::string& bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t n = static_cast<std::uint8_t>(bytes[i]) << 16 | static_cast<std::uint8_t>(bytes[i + 1]) << 8 |
                            static_cast<std::uint8_t>(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kDigits[(n >> s) & 63];
  }
  if (i < bytes.size()) {
    std::uint32_t n = static_cast<std::uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= static_cast<std::uint8_t>(bytes[i + 1]) << 8;
    out += kDigits[(n >> 18) & 63];
    out += kDigits[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

Json PulsesJson(const arm::PulseWidths& p) { return Json::Numbers(p.begin(), p.end()); }

Json TargetsJson(const calib::TargetPositions& p_CT, int targets) {
  Json out = Json::MakeObject();
  for (int k = 0; k < targets; ++k) {
    out.Set(std::string(arm::TargetName(static_cast<arm::Target>(k))), p_CT[k] ? Mm(*p_CT[k]) : Json());
  }
  return out;
}

const char* RoleName(calib::PoseRole role) {
  switch (role) {
    case calib::PoseRole::kProbe:
      return "probe";
    case calib::PoseRole::kBase:
      return "base";
    case calib::PoseRole::kSweep:
      return "sweep";
    case calib::PoseRole::kValidation:
      return "validation";
  }
  return "?";
}

// The amplitude for display: √(A / A_99%) in 0…255 grey, so dark table and bright discs both show.
std::vector<std::uint8_t> AmplitudeGrey(const tof::Frame& frame) {
  std::vector<float> finite;
  finite.reserve(frame.amplitude.size());
  for (const float a : frame.amplitude) {
    if (std::isfinite(a) && a > 0) finite.push_back(a);
  }
  double top = 1;
  if (!finite.empty()) {
    const std::size_t k = finite.size() * 99 / 100;
    std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k), finite.end());
    top = std::max(1e-12, static_cast<double>(finite[k]));
  }
  std::vector<std::uint8_t> grey(frame.amplitude.size(), 0);
  for (std::size_t i = 0; i < grey.size(); ++i) {
    const double a = frame.amplitude[i];
    if (std::isfinite(a) && a > 0) grey[i] = static_cast<std::uint8_t>(std::lround(255 * std::sqrt(std::min(1.0, a / top))));
  }
  return grey;
}

// The display amplitude as RGB with `tint`ed pixels (non-zero in `mask`) blended towards `colour`.
std::string TintedAmplitudePng(const tof::Frame& frame, const std::vector<std::uint8_t>& mask,
                               const std::array<int, 3>& colour) {
  const std::vector<std::uint8_t> grey = AmplitudeGrey(frame);
  tof::Rgb8Image image{frame.width, frame.height, std::vector<std::uint8_t>(grey.size() * 3)};
  for (std::size_t i = 0; i < grey.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      image.pixels[3 * i + c] =
          mask.empty() || !mask[i] ? grey[i] : static_cast<std::uint8_t>((grey[i] + 2 * colour[c]) / 3);
    }
  }
  return tof::EncodeRgb8Png(image);
}

void RangeJson(const tof::Frame& frame, Json& out) {
  const auto scale = tof::AutoRangeScale(frame);
  out.Set("range_png", PngDataUri(tof::EncodeRangePng(frame, scale)))
      .Set("range_min_m", scale ? Json(scale->min_m) : Json())
      .Set("range_max_m", scale ? Json(scale->max_m) : Json());
}

}  // namespace

int DefaultCaptureNumber() {
  const calib::ProcedureConfig plan;
  return static_cast<int>(plan.probe_offsets_us.size() + plan.base_offsets_us.size() / 2) + 1;
}

std::string PngDataUri(const std::string& png) { return "data:image/png;base64," + Base64(png); }

std::vector<calib::QualityGate> QualityGates(const calib::EstimateResult& r, const calib::EstimatorConfig& config,
                               const arm::ArmModel& nominal) {
  std::vector<calib::QualityGate> gates;
  auto add = [&](std::string name, double value, double bar, bool at_most, std::string unit) {
    const bool pass = at_most ? value <= bar : value >= bar;
    gates.push_back({std::move(name), value, bar, at_most, std::move(unit), pass});
  };
  const int targets = nominal.geometry.tool_target ? 4 : 3;
  for (int k = 0; k < targets; ++k) {
    if (r.needed[k] == 0) continue;
    add(std::string(arm::TargetName(static_cast<arm::Target>(k))) + " target missing",
        100.0 * r.missing[k] / r.needed[k], 100 * config.max_missing_fraction, true, "% of poses");
  }
  const calib::Calibration& c = r.calibration;
  for (const calib::SweepResult& s : r.sweeps) {
    const std::string joint(arm::JointName(s.joint));
    const double n = static_cast<double>(s.pulse_us.size());
    add(joint + " sweep points", n, config.min_sweep_points, false, "points");
    add(joint + " sweep r²", s.fit.r2, config.min_r2, false, "");
    add(joint + " sweep residual RMS", s.fit.residual_rms_deg, config.max_sweep_residual_rms_deg, true, "°");
    add(joint + " sweep rejected", n > 0 ? 100.0 * s.fit.rejected.size() / n : 0, 100 * config.max_rejected_fraction,
        true, "% of points");
  }
  add("refinement converged", c.refinement.converged ? 1 : 0, 1, false, "");
  add("refinement residual RMS", c.refinement.residual_rms_mm, config.max_fit_rms_mm, true, "mm");
  add("refinement residual max", c.refinement.residual_max_mm, config.max_fit_max_mm, true, "mm");
  add("validation RMS", c.validation_rms_mm, config.max_validation_rms_mm, true, "mm");
  add("validation max", c.validation_max_mm, config.max_validation_max_mm, true, "mm");
  add("validation poses", c.validation_poses, config.min_validation_poses, false, "poses");
  return gates;
}

Json GatesJson(const std::vector<calib::QualityGate>& gate_list) {
  Json gates = Json::MakeArray();
  for (const calib::QualityGate& gate : gate_list) {
    gates.Push(Json::MakeObject()
                   .Set("name", gate.name)
                   .Set("value", gate.value)
                   .Set("bar", gate.bar)
                   .Set("at_most", gate.at_most)
                   .Set("unit", gate.unit)
                   .Set("pass", gate.pass));
  }
  return gates;
}

Json CalibrationCaptureJson(const tof::Frame& frame, const tof::CameraModel& camera, const arm::ArmModel& nominal,
                            int pose, const std::string& role) {
  targets::TargetFinderConfig config;
  config.identification.separations.shoulder_elbow = nominal.geometry.shoulder_elbow;
  config.identification.separations.elbow_wrist = nominal.geometry.elbow_wrist;
  config.identification.separations.wrist_tool = nominal.geometry.tool_target;
  config.disc_diameter = nominal.geometry.target_diameter;
  targets::TargetFinder finder(camera, config);
  const targets::FoundTargets& found = finder.Find(frame);
  const targets::Segmentation& seg = finder.segmentation();
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(frame.pixel_count()), 0);
  for (const int i : seg.pixels) mask[static_cast<std::size_t>(i)] = 1;
  Json list = Json::MakeArray();
  for (std::size_t k = 0; k < found.targets.size(); ++k) {
    const targets::FoundTarget& t = found.targets[k];
    std::optional<arm::Target> name;
    const auto& of_name = found.identification.observation_of_name;
    for (std::size_t n = 0; n < of_name.size(); ++n) {
      if (of_name[n] == static_cast<int>(k)) name = static_cast<arm::Target>(n);
    }
    list.Push(Json::MakeObject()
                  .Set("name", name ? Json(std::string(arm::TargetName(*name))) : Json())
                  .Set("u", t.observation.pixel.x())
                  .Set("v", t.observation.pixel.y())
                  .Set("pixels", t.observation.pixels)
                  .Set("p_C_mm", t.observation.has_position ? Mm(t.observation.p_C) : Json())
                  .Set("doubt", t.doubt.empty() ? Json() : Json(t.doubt)));
  }
  Json out = Json::MakeObject();
  out.Set("pose", pose)
      .Set("role", role)
      .Set("width", frame.width)
      .Set("height", frame.height)
      .Set("amplitude_png", PngDataUri(TintedAmplitudePng(frame, mask, {255, 140, 0})))
      .Set("threshold", found.threshold);
  RangeJson(frame, out);
  out.Set("targets", list);
  return out;
}

std::string CalibrationMethod(const std::string& calibration_source) {
  return calibration_source.rfind("markerless", 0) == 0 ? "markerless" : "discs";
}

Json CalibrationResultsJson(const calib::CalibrationRun& run, const calib::EstimatorConfig& config,
                            const arm::ArmModel& nominal, const Provenance& provenance, Json capture) {
  return CalibrationResultsJson(run, QualityGates(run.estimate, config, nominal), nominal, provenance,
                                std::move(capture));
}

Json CalibrationResultsJson(const calib::CalibrationRun& run, const std::vector<calib::QualityGate>& gate_list,
                            const arm::ArmModel& nominal, const Provenance& provenance, Json capture) {
  const calib::EstimateResult& r = run.estimate;
  const calib::Calibration& c = r.calibration;
  const int targets = nominal.geometry.tool_target ? 4 : 3;

  Json servos = Json::MakeArray();
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    const calib::ServoCalibration& q = c.servos[j];
    const arm::ServoMap& m = c.arm.servos[j];
    servos.Push(Json::MakeObject()
                    .Set("joint", std::string(arm::JointName(static_cast<arm::Joint>(j))))
                    .Set("calibrated", q.calibrated)
                    .Set("gain_deg_per_us", m.gain_deg_per_us)
                    .Set("gain_sigma_deg_per_us", q.gain_sigma_deg_per_us)
                    .Set("offset_deg", m.offset_deg)
                    .Set("offset_sigma_deg", q.offset_sigma_deg)
                    .Set("r2", q.r2)
                    .Set("residual_rms_deg", q.residual_rms_deg)
                    .Set("points_used", q.points_used)
                    .Set("rejected", static_cast<int>(q.rejected.size())));
  }
  const arm::ArmGeometry& g = c.arm.geometry;
  const calib::GeometrySigma& gs = c.geometry_sigma;
  Json geometry = Json::MakeArray();
  auto length = [&](const std::string& name, double value_m, double sigma_mm) {
    geometry.Push(Json::MakeObject().Set("name", name).Set("value_mm", value_m * 1e3).Set("sigma_mm", sigma_mm));
  };
  length("shoulder_elbow", g.shoulder_elbow, gs.shoulder_elbow_mm);
  length("elbow_wrist", g.elbow_wrist, gs.elbow_wrist_mm);
  length("wrist_tool", g.wrist_tool, gs.wrist_tool_mm);
  length("target_offset", g.target_offset, gs.target_offset_mm);
  if (g.tool_target) length("tool_target", *g.tool_target, gs.tool_target_mm);

  Json gates = GatesJson(gate_list);

  Json sweeps = Json::MakeArray();
  for (const calib::SweepResult& s : r.sweeps) {
    Json points = Json::MakeArray();
    for (std::size_t i = 0; i < s.pulse_us.size(); ++i) {
      const bool kept = i < s.fit.kept.size() ? static_cast<bool>(s.fit.kept[i]) : true;
      std::string reason;
      if (!kept) {
        for (const calib::RejectedPoint& p : s.fit.rejected) {
          if (p.pulse_us == s.pulse_us[i]) reason = p.reason;
        }
      }
      points.Push(Json::MakeObject()
                      .Set("pulse_us", s.pulse_us[i])
                      .Set("angle_deg", s.angle_deg[i])
                      .Set("residual_deg", i < s.fit.residual_deg.size() ? Json(s.fit.residual_deg[i]) : Json())
                      .Set("kept", kept)
                      .Set("reason", kept ? Json() : Json(reason)));
    }
    sweeps.Push(Json::MakeObject()
                    .Set("joint", std::string(arm::JointName(s.joint)))
                    .Set("gain_deg_per_us", s.fit.gain_deg_per_us)
                    .Set("offset_deg", s.fit.offset_deg)
                    .Set("r2", s.fit.r2)
                    .Set("residual_rms_deg", s.fit.residual_rms_deg)
                    .Set("points", points));
  }

  Json poses = Json::MakeArray();
  Json validation = Json::MakeArray();
  const auto& observed = run.procedure.data.poses;
  for (std::size_t i = 0; i < observed.size(); ++i) {
    const calib::PoseObservation& p = observed[i];
    poses.Push(Json::MakeObject()
                   .Set("index", static_cast<int>(i) + 1)
                   .Set("role", RoleName(p.role))
                   .Set("swept", p.role == calib::PoseRole::kSweep ? Json(std::string(arm::JointName(p.swept))) : Json())
                   .Set("pulse_us", PulsesJson(p.pulses))
                   .Set("targets_C_mm", TargetsJson(p.p_CT, targets)));
    if (p.role != calib::PoseRole::kValidation) continue;
    calib::TargetPositions predicted;
    Json errors = Json::MakeObject();
    for (int k = 0; k < targets; ++k) {
      const auto target = static_cast<arm::Target>(k);
      predicted[k] = arm::PredictTarget(c.arm, c.X_CB, p.pulses, target);
      errors.Set(std::string(arm::TargetName(target)),
                 p.p_CT[k] && predicted[k] ? Json((*predicted[k] - *p.p_CT[k]).norm() * 1e3) : Json());
    }
    validation.Push(Json::MakeObject()
                        .Set("index", static_cast<int>(i) + 1)
                        .Set("pulse_us", PulsesJson(p.pulses))
                        .Set("measured_C_mm", TargetsJson(p.p_CT, targets))
                        .Set("predicted_C_mm", TargetsJson(predicted, targets))
                        .Set("error_mm", errors));
  }

  Json axis;
  if (r.axis) {
    Json circles = Json::MakeArray();
    for (const calib::Circle3& k : r.axis->circles) {
      circles.Push(Json::MakeObject()
                       .Set("center_C_mm", Mm(k.center))
                       .Set("normal_C", Plain(k.normal))
                       .Set("radius_mm", k.radius * 1e3)
                       .Set("rms_mm", k.rms_residual * 1e3));
    }
    axis = Json::MakeObject()
               .Set("point_C_mm", Mm(r.axis->point))
               .Set("direction_C", Plain(r.axis->direction))
               .Set("center_rms_mm", r.axis->center_rms * 1e3)
               .Set("circles", circles);
  }

  Json refusals = Json::MakeArray();
  for (const std::string& why : r.refusals) refusals.Push(why);
  const common::Vector3& rs = c.X_CB_rotation_sigma_deg;
  return Json::MakeObject()
      .Set("format", kCalibrationResultsFormat)
      .Set("provenance", Json::MakeObject()
                             .Set("tofarm_version", provenance.tofarm_version)
                             .Set("created", provenance.created)
                             .Set("source", provenance.source)
                             .Set("command_line", provenance.command_line))
      .Set("accepted", r.accepted)
      .Set("refusals", refusals)
      .Set("servos", servos)
      .Set("method", CalibrationMethod(c.source))
      .Set("base_point_C_mm", Mm(c.X_CB.translation()))
      .Set("R_CB", RotationRows(c.X_CB.rotation()))
      .Set("base_point_sigma_mm", Plain(c.X_CB_translation_sigma_mm))
      .Set("rotation_sigma_deg", Plain(rs))
      .Set("geometry", geometry)
      .Set("gates", gates)
      .Set("refinement", RefinementJson(c.refinement))
      .Set("validation_rms_mm", c.validation_rms_mm)
      .Set("validation_max_mm", c.validation_max_mm)
      .Set("procedure", ProcedureJson(run))
      .Set("sweeps", sweeps)
      .Set("poses", poses)
      .Set("base_axis", axis)
      .Set("validation", validation)
      .Set("capture", std::move(capture));
}

Json RefinementJson(const calib::RefinementReport& r) {
  return Json::MakeObject()
      .Set("converged", r.converged)
      .Set("iterations", r.iterations)
      .Set("initial_cost", r.initial_cost)
      .Set("final_cost", r.final_cost)
      .Set("observations", r.observations)
      .Set("residual_rms_mm", r.residual_rms_mm)
      .Set("residual_max_mm", r.residual_max_mm)
      .Set("sigma_source", r.sigma_source)
      .Set("variance_factor", r.variance_factor);
}

Json ProcedureJson(const calib::CalibrationRun& run) {
  const calib::Calibration& c = run.estimate.calibration;
  Json skipped = Json::MakeArray();
  for (const std::string& why : run.procedure.skipped) skipped.Push(why);
  Json phases = Json::MakeArray();
  for (const calib::PhaseTiming& p : run.procedure.phases) {
    phases.Push(Json::MakeObject()
                    .Set("phase", p.name)
                    .Set("poses", p.poses)
                    .Set("moves", p.moves)
                    .Set("move_s", p.move_s)
                    .Set("settle_s", p.settle_s)
                    .Set("frames", p.frames)
                    .Set("capture_s", p.capture_s)
                    .Set("real_hardware_s", p.total_s()));
  }
  return Json::MakeObject()
      .Set("moves", c.procedure.moves)
      .Set("captures", c.procedure.captures)
      .Set("frames_per_capture", c.procedure.frames_per_capture)
      .Set("frames", c.procedure.frames)
      .Set("poses_missing_targets", c.procedure.poses_missing_targets)
      .Set("skipped", skipped)
      .Set("real_hardware_s", c.procedure.real_hardware_s)
      .Set("phases", phases)
      .Set("simulated_s", run.procedure.controller_time_s);
}

Json PickCaptureJson(const tof::Frame& scene, const tof::CameraModel& camera, const objects::FindResult& found) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(scene.pixel_count()), 0);
  Json list = Json::MakeArray();
  for (const objects::FoundObject& o : found.objects) {
    int min_u = scene.width, min_v = scene.height, max_u = -1, max_v = -1;
    for (const int i : o.pixels) {
      mask[static_cast<std::size_t>(i)] = 1;
      min_u = std::min(min_u, i % scene.width);
      max_u = std::max(max_u, i % scene.width);
      min_v = std::min(min_v, i / scene.width);
      max_v = std::max(max_v, i / scene.width);
    }
    const auto axis_px = camera.Project(o.estimate.axis_C);
    const auto surface_px = camera.Project(o.estimate.surface_C);
    auto px = [](const std::optional<common::Vector2>& p) {
      return p ? Json(Json::Array{p->x(), p->y()}) : Json();
    };
    list.Push(Json::MakeObject()
                  .Set("name", o.name)
                  .Set("pixels", static_cast<int>(o.pixels.size()))
                  .Set("box_px", Json(Json::Array{min_u, min_v, max_u, max_v}))
                  .Set("axis_px", px(axis_px))
                  .Set("surface_px", px(surface_px))
                  .Set("axis_C_mm", Mm(o.estimate.axis_C))
                  .Set("width_mm", o.estimate.width * 1e3)
                  .Set("height_mm", o.estimate.height * 1e3));
  }
  tof::Rgb8Image mask_image{scene.width, scene.height, std::vector<std::uint8_t>(mask.size() * 3)};
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const std::uint8_t v = mask[i] ? 255 : 0;
    mask_image.pixels[3 * i] = v;
    mask_image.pixels[3 * i + 1] = v;
    mask_image.pixels[3 * i + 2] = v;
  }
  Json out = Json::MakeObject();
  out.Set("width", scene.width)
      .Set("height", scene.height)
      .Set("amplitude_png", PngDataUri(TintedAmplitudePng(scene, mask, {0, 200, 255})))
      .Set("mask_png", PngDataUri(tof::EncodeRgb8Png(mask_image)))
      .Set("changed_fraction", found.changed_fraction);
  RangeJson(scene, out);
  out.Set("objects", list);
  return out;
}

}  // namespace tofarm::report
