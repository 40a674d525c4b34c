#include "tofarm/targets/precise_capture.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tofarm/common/number_format.h"

namespace tofarm::targets {

void PreciseCaptureConfig::Validate() const {
  if (!(target_sigma_mm > 0 && target_sigma_mm < 100)) {
    throw std::invalid_argument("precise capture: target_sigma_mm " + std::to_string(target_sigma_mm) +
                                " must be in (0, 100)");
  }
  if (probe_frames < 1 || probe_frames > 10000) {
    throw std::invalid_argument("precise capture: probe_frames " + std::to_string(probe_frames) +
                                " must be in [1, 10000]");
  }
  if (max_frames < probe_frames || max_frames > 100000) {
    throw std::invalid_argument("precise capture: max_frames " + std::to_string(max_frames) +
                                " must be in [probe_frames, 100000]");
  }
}

double WorstSigmaAlongRay(const FoundTargets& found) {
  double worst = std::numeric_limits<double>::quiet_NaN();
  for (const FoundTarget& t : found.targets) {
    if (!t.name || !t.trusted() || t.observation.p_C.norm() <= 0) continue;
    const common::Vector3 ray = t.observation.p_C.normalized();
    const double var = ray.dot(t.observation.covariance_C * ray);
    if (!std::isfinite(var)) continue;
    const double s = std::sqrt(std::max(var, 0.0));
    if (!(s <= worst)) worst = s;
  }
  return worst;
}

PreciseCaptureResult CapturePrecise(tof::Camera& camera, TargetFinder& finder, const PreciseCaptureConfig& config,
                                    const std::optional<std::vector<common::Vector3>>& predicted,
                                    const std::optional<std::vector<double>>& predicted_visible) {
  config.Validate();
  PreciseCaptureResult r;
  r.frame = camera.CaptureAveraged(config.probe_frames);
  r.frames = r.frames_captured = config.probe_frames;
  const double target = config.target_sigma_mm * 1e-3;
  r.probe_sigma_mm = r.sigma_mm = 1e3 * WorstSigmaAlongRay(finder.Find(r.frame, predicted, predicted_visible));
  if (!std::isfinite(r.probe_sigma_mm)) {
    r.problem = "no target named in the first " + std::to_string(config.probe_frames) + " frames";
    return r;
  }
  const double ratio = r.probe_sigma_mm * 1e-3 / target;
  const double wanted = std::ceil(config.probe_frames * ratio * ratio);
  if (wanted <= config.probe_frames) return r;
  const int frames = static_cast<int>(std::min<double>(wanted, config.max_frames));
  r.frame = camera.CaptureAveraged(frames);
  r.frames = frames;
  r.frames_captured += frames;
  r.sigma_mm = 1e3 * WorstSigmaAlongRay(finder.Find(r.frame, predicted, predicted_visible));
  if (wanted > config.max_frames) {
    r.problem = "the least precise target needs " + common::FormatFixed(wanted, 0) + " frames for " +
                common::FormatFixed(config.target_sigma_mm, 3) + " mm; capped at " + std::to_string(config.max_frames) +
                " (" + common::FormatFixed(r.sigma_mm, 3) + " mm)";
  }
  return r;
}

}  // namespace tofarm::targets
