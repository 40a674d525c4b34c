#include "tofarm/studies/precision_experiment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "tofarm/targets/segmentation.h"

namespace tofarm::studies {
namespace {

using common::Vector3;

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

sim::Scene TableOneScene() {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.present = false;
  const common::RigidTransform X_WC = scene.camera.X_WC();
  const Vector3 view = X_WC.linear().col(2), across = X_WC.linear().col(0);
  const Vector3 centre = X_WC.translation() + 0.9 * view;
  for (int k = 0; k < 4; ++k) {
    sim::SceneObject o;
    o.name = "point_" + std::to_string(k + 1);
    o.shape = sim::SceneObject::Shape::kCylinder;
    o.size = Vector3(kPaperDiameterMm[k] * 1e-3, 0.001, 0);
    const Vector3 face = centre + (k - 1.5) * 0.070 * across;
    const Vector3 axis = (X_WC.translation() - face).normalized();
    o.position_W = face - axis * 0.0005;
    o.R_WO.col(2) = axis;
    o.R_WO.col(0) = common::AnyOrthogonal(axis);
    o.R_WO.col(1) = axis.cross(o.R_WO.col(0));
    o.material.kind = sim::Material::Kind::kRetroReflective;
    o.material.reflectivity = sim::kBlackSheetingGain;
    scene.objects.push_back(o);
  }
  return scene;
}

void ApplyTableOneTargetVibration(sim::Scene& scene) {
  if (scene.objects.size() != 4) {
    throw std::invalid_argument("Table 1 target vibration: the scene has " +
                                std::to_string(scene.objects.size()) + " objects, not 4");
  }
  for (std::size_t k = 0; k < 4; ++k) {
    scene.objects[k].vibration_um = kTableOneVibrationUm[k];
    scene.objects[k].vibration_correlation_time_s = kTableOneVibrationCorrelationTimeS;
  }
}

std::vector<PrecisionDisc> RetroDiscsOf(const sim::Scene& scene) {
  const common::RigidTransform X_CW = scene.camera.X_WC().inverse();
  std::vector<PrecisionDisc> discs;
  for (const sim::SceneObject& o : scene.objects) {
    if (o.shape != sim::SceneObject::Shape::kCylinder ||
        o.material.kind != sim::Material::Kind::kRetroReflective) {
      continue;
    }
    Vector3 axis = o.R_WO.col(2);
    if (axis.dot(scene.camera.position_W - o.position_W) < 0) axis = -axis;
    PrecisionDisc d;
    d.diameter = o.size.x();
    d.model.radius = o.size.x() / 2;
    d.model.center_C = X_CW * (o.position_W + axis * o.size.y() / 2);
    d.model.normal_C = X_CW.linear() * axis;
    discs.push_back(d);
  }
  return discs;
}

targets::CentroidConfig CentroidConfigFor(const sim::Scene& scene, targets::CentroidMethod method) {
  targets::CentroidConfig config;
  config.method = method;
  config.modulation_frequency_hz = scene.camera.model.modulation_frequency_hz;
  config.common_mode_range_sigma = scene.camera.sensor.range_jitter_mm * 1e-3;
  return config;
}

std::optional<targets::DiscBoundInputs> BoundInputsFromCapture(const tof::Frame& capture,
                                                               const tof::CameraModel& camera,
                                                               const targets::DiscModel& disc,
                                                               int frames, double jitter_per_frame) {
  if (!capture.averaged()) return std::nullopt;
  const auto c = camera.Project(disc.center_C);
  if (!c) return std::nullopt;
  targets::DiscBoundInputs in;
  const std::size_t pixels = static_cast<std::size_t>(camera.pixel_count());
  in.sigma_range.assign(pixels, NAN);
  in.sigma_amplitude.assign(pixels, NAN);
  const double root_frames = std::sqrt(static_cast<double>(frames));
  for (std::size_t i = 0; i < pixels; ++i) {
    // Range statistics are over the frames where the pixel was valid, amplitude ones over all.
    const double sd = capture.distance_std[i];
    if (std::isfinite(sd) && capture.count[i] >= 2) {
      in.sigma_range[i] =
          static_cast<float>(std::sqrt(std::max(sd * sd - jitter_per_frame * jitter_per_frame, 0.0)) /
                             std::sqrt(static_cast<double>(capture.count[i])));
    }
    in.sigma_amplitude[i] = static_cast<float>(capture.amplitude_std[i] / root_frames);
  }
  in.common_mode_range_sigma = jitter_per_frame / root_frames;
  // Full and background amplitude: the coverage-weighted least-squares level and the
  // median of the uncovered pixels near the disc.
  std::vector<double> bg;
  std::vector<std::pair<double, double>> covered;  // (f, A)
  const int r_px = static_cast<int>(disc.radius / disc.center_C.z() * camera.intrinsics().fx) + 4;
  for (int v = int(c->y()) - r_px; v <= int(c->y()) + r_px; ++v) {
    for (int u = int(c->x()) - r_px; u <= int(c->x()) + r_px; ++u) {
      if (u < 0 || v < 0 || u >= camera.width() || v >= camera.height()) continue;
      const int i = v * camera.width() + u;
      const double f = targets::DiscCoverage(camera, disc, i);
      if (f == 0) bg.push_back(capture.amplitude[static_cast<std::size_t>(i)]);
      else covered.emplace_back(f, capture.amplitude[static_cast<std::size_t>(i)]);
    }
  }
  in.background_amplitude = Median(bg);
  double sfa = 0, sff = 0;
  for (const auto& [f, a] : covered) {
    sfa += f * (a - in.background_amplitude);
    sff += f * f;
  }
  in.full_amplitude = sff > 0 ? sfa / sff : 0;
  if (!(in.full_amplitude > 0) || !std::isfinite(in.background_amplitude)) return std::nullopt;
  return in;
}

std::vector<PrecisionRow> RunPrecision(sim::Simulation& simulation,
                                       const std::vector<PrecisionDisc>& discs,
                                       const PrecisionConfig& config) {
  sim::SimCamera& camera = simulation.camera();
  const tof::CameraModel& model = camera.model();
  targets::Segmenter segmenter;
  targets::CentroidEstimator estimator(model, config.centroid);
  const std::size_t n = discs.size();
  std::vector<PrecisionRow> rows(n);
  tof::Frame first;
  for (int capture = 0; capture < config.captures; ++capture) {
    const tof::Frame frame = camera.CaptureAveraged(config.average);
    if (config.progress) config.progress(capture + 1);
    if (capture == 0) first = frame;
    const targets::Segmentation seg = segmenter.Segment(frame);
    const std::vector<targets::TargetObservation> obs = estimator.EstimateAll(frame, seg);
    for (std::size_t d = 0; d < n; ++d) {
      double best = 0.5 * discs[d].diameter;
      const targets::TargetObservation* match = nullptr;
      for (const auto& o : obs) {
        const double e = (o.p_C - discs[d].model.center_C).norm();
        if (o.has_position && e < best) {
          best = e;
          match = &o;
        }
      }
      if (match != nullptr) rows[d].observations.push_back(*match);
    }
  }
  const double jitter = simulation.scene().camera.sensor.range_jitter_mm * 1e-3;
  for (std::size_t d = 0; d < n; ++d) {
    PrecisionRow& r = rows[d];
    const auto& e = r.observations;
    r.captures_found = static_cast<int>(e.size());
    if (e.size() >= 2) {
      const double m = static_cast<double>(e.size());
      Vector3 mean = Vector3::Zero(), reported = Vector3::Zero();
      for (const auto& o : e) {
        mean += o.p_C / m;
        reported += o.sigma_C / m;
      }
      Vector3 var = Vector3::Zero();
      for (const auto& o : e) var += (o.p_C - mean).cwiseAbs2() / (m - 1);
      r.std_C = var.cwiseSqrt();
      r.bias_C = mean - discs[d].model.center_C;
      r.reported_C = reported;
    }
    r.bound_inputs = BoundInputsFromCapture(first, model, discs[d].model, config.average, jitter);
    if (r.bound_inputs) {
      const sim::SensorConfig& sensor = simulation.scene().camera.sensor;
      r.bound_inputs->sensor_supersample = sensor.supersampling;
      // The mount wander's mean over one capture's frames (docs/tof_model.md, "Realism").
      const double period = camera.frame_period_s();
      r.bound_inputs->common_mode_pan_sigma = sensor.WanderSigmaOfAverage(
          sensor.mount_wander_pan_urad * 1e-6, config.average, period);
      r.bound_inputs->common_mode_tilt_sigma = sensor.WanderSigmaOfAverage(
          sensor.mount_wander_tilt_urad * 1e-6, config.average, period);
      r.bound = targets::DiscCentreBound(model, discs[d].model, *r.bound_inputs);
      r.bound_C = r.bound.sigma_C;
    }
  }
  return rows;
}

}  // namespace tofarm::studies
