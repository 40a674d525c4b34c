#include "tofarm/targets/target_finder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "tofarm/common/units.h"

namespace tofarm::targets {

void TargetFinderConfig::Validate() const {
  segmentation.Validate();
  centroid.Validate();
  identification.Validate();
  if (disc_diameter && !(*disc_diameter > 0 && *disc_diameter < 1)) {
    throw std::invalid_argument("target finder: disc_diameter " + std::to_string(*disc_diameter) +
                                " m must be in (0, 1)");
  }
  if (!(min_area_ratio > 0 && min_area_ratio < 1 && max_area_ratio > 1)) {
    throw std::invalid_argument("target finder: the area ratios must satisfy 0 < min_area_ratio (" +
                                std::to_string(min_area_ratio) + ") < 1 < max_area_ratio (" +
                                std::to_string(max_area_ratio) + ")");
  }
  if (!(min_moment_ratio >= 0 && min_moment_ratio < 1)) {
    throw std::invalid_argument("target finder: min_moment_ratio " + std::to_string(min_moment_ratio) +
                                " must be in [0, 1)");
  }
  if (!(area_sigmas >= 0 && area_sigmas < 100)) {
    throw std::invalid_argument("target finder: area_sigmas " + std::to_string(area_sigmas) +
                                " must be in [0, 100)");
  }
  if (!(lowest_area_ratio > 0 && lowest_area_ratio < 1)) {
    throw std::invalid_argument("target finder: lowest_area_ratio " + std::to_string(lowest_area_ratio) +
                                " must be in (0, 1)");
  }
  if (min_moment_pixels < 1) {
    throw std::invalid_argument("target finder: min_moment_pixels " + std::to_string(min_moment_pixels) +
                                " must be >= 1");
  }
  if (!(min_predicted_visible >= 0 && min_predicted_visible <= 1)) {
    throw std::invalid_argument("target finder: min_predicted_visible " + std::to_string(min_predicted_visible) +
                                " must be in [0, 1]");
  }
  if (!(max_saturated_fraction >= 0 && max_saturated_fraction <= 1)) {
    throw std::invalid_argument("target finder: max_saturated_fraction " +
                                std::to_string(max_saturated_fraction) + " must be in [0, 1]");
  }
  if (max_targets < 1 || max_targets > 64) {
    throw std::invalid_argument("target finder: max_targets " + std::to_string(max_targets) +
                                " must be in [1, 64]");
  }
}

double TargetFinderConfig::AreaLimit(double area_ratio_sigma) const {
  const double sigma = std::isfinite(area_ratio_sigma) ? area_ratio_sigma : 0.0;
  return std::min(min_area_ratio, std::max(lowest_area_ratio, 1 - area_sigmas * sigma));
}

TargetFinder::TargetFinder(const tof::CameraModel& camera, TargetFinderConfig config)
    : config_((config.Validate(), std::move(config))),
      segmenter_(config_.segmentation),
      estimator_(camera, config_.centroid) {}

std::string TargetFinder::Doubt(FoundTarget& t) const {
  const TargetObservation& o = t.observation;
  t.area_ratio = t.area_ratio_sigma = t.moment_ratio = std::numeric_limits<double>::quiet_NaN();
  if (!o.has_position) return "no valid 3D pixel";
  char buf[160];
  if (config_.disc_diameter && std::isfinite(o.area)) {
    const double r = 0.5 * *config_.disc_diameter;
    t.area_ratio = o.area / (common::kPi * r * r);
    t.area_ratio_sigma = o.area_sigma / (common::kPi * r * r);
    t.moment_ratio = o.moments.x() / (0.25 * r * r);
    // Below the limit by more than the area's own 1σ allows, down to lowest_area_ratio.
    if (t.area_ratio < config_.AreaLimit(t.area_ratio_sigma)) {
      if (!o.plane.fitted) {
        // No plane through its pixels (too few, or nearly in a line: a disc seen almost edge-on):
        // the area is on a plane facing the camera, short of a tilted disc's by cos(tilt), and
        // the position rests on that plane too.
        std::snprintf(buf, sizeof buf,
                      "no plane fitted to its pixels: %.0f %% of a whole disc's area on a plane facing the camera "
                      "(%d pixels)",
                      100 * t.area_ratio, o.pixels);
        return buf;
      }
      std::snprintf(buf, sizeof buf, "partly hidden: %.0f %% of a whole disc's area (1 sigma %.0f %%, %d pixels)",
                    100 * t.area_ratio, 100 * (std::isfinite(t.area_ratio_sigma) ? t.area_ratio_sigma : 0.0), o.pixels);
      return buf;
    }
    if (t.area_ratio > config_.max_area_ratio) {
      std::snprintf(buf, sizeof buf, "not one disc: %.1f times a disc's area (%d pixels)", t.area_ratio,
                    o.pixels);
      return buf;
    }
    if (o.pixels >= config_.min_moment_pixels && t.moment_ratio < config_.min_moment_ratio) {
      std::snprintf(buf, sizeof buf,
                    "partly hidden: its shape, second moments %.2f / %.2f of a whole disc's (%d pixels)",
                    t.moment_ratio, o.moments.y() / (0.25 * r * r), o.pixels);
      return buf;
    }
  }
  if (o.nan_pixels > config_.max_saturated_fraction * o.pixels) {
    std::snprintf(buf, sizeof buf, "saturated: %d of %d pixels without a range", o.nan_pixels, o.pixels);
    return buf;
  }
  return {};
}

const FoundTargets& TargetFinder::Find(const tof::Frame& frame,
                                       const std::optional<std::vector<common::Vector3>>& predicted,
                                       const std::optional<std::vector<double>>& predicted_visible) {
  segmenter_.Segment(frame, segmentation_);
  NameComponents(frame, predicted, predicted_visible);
  if (result_.identification.identified() || !config_.range_normalised_retry ||
      frame.distance.size() != static_cast<std::size_t>(frame.pixel_count())) {
    return result_;
  }
  // Not named on amplitude: a bright diffuse surface near the camera (a table) may have
  // taken the threshold or swallowed the discs into one component. Once more on A·d², where
  // a retro-reflector stands out from any diffuse surface whatever its range; the first
  // result stays when this one names no more.
  auto named = [](const FoundTargets& r) {
    return std::count_if(r.targets.begin(), r.targets.end(), [](const FoundTarget& t) { return t.name.has_value(); });
  };
  const auto named_before = named(result_);
  std::swap(segmentation_, retry_segmentation_);
  std::swap(result_, retry_result_);
  segmenter_.SegmentRangeNormalised(frame, segmentation_);
  NameComponents(frame, predicted, predicted_visible);
  if (!result_.identification.identified()) {
    if (named(result_) <= named_before) {
      std::swap(segmentation_, retry_segmentation_);
      std::swap(result_, retry_result_);
    }
  }
  return result_;
}

void TargetFinder::NameComponents(const tof::Frame& frame,
                                  const std::optional<std::vector<common::Vector3>>& predicted,
                                  const std::optional<std::vector<double>>& predicted_visible) {
  result_.threshold = segmentation_.threshold;
  result_.range_normalised = segmentation_.range_normalised;
  result_.components = static_cast<int>(segmentation_.components.size());
  const std::size_t n =
      std::min(segmentation_.components.size(), static_cast<std::size_t>(config_.max_targets));
  result_.targets.resize(n);
  positions_.clear();
  position_owner_.clear();
  for (std::size_t k = 0; k < n; ++k) {
    FoundTarget& t = result_.targets[k];
    t.observation = estimator_.Estimate(frame, segmentation_, segmentation_.components[k]);
    t.name.reset();
    t.doubt = Doubt(t);
    if (t.observation.has_position && !(t.area_ratio > config_.max_area_ratio)) {
      positions_.push_back(t.observation.p_C);
      position_owner_.push_back(static_cast<int>(k));
    }
  }
  result_.identification = IdentifyTargets(positions_, config_.identification, predicted);
  // Map the identification (over targets with a position) back onto all targets.
  for (int name = 0; name < static_cast<int>(result_.identification.observation_of_name.size());
       ++name) {
    int& obs = result_.identification.observation_of_name[static_cast<std::size_t>(name)];
    if (obs < 0) continue;
    obs = position_owner_[static_cast<std::size_t>(obs)];
    if (result_.identification.identified()) {
      FoundTarget& t = result_.targets[static_cast<std::size_t>(obs)];
      t.name = static_cast<Target>(name);
      // What the pose estimate predicts: a disc partly behind the arm's parts, even when
      // nothing in its pixels tells it from a whole one.
      if (predicted_visible && static_cast<std::size_t>(name) < predicted_visible->size() && t.doubt.empty()) {
        const double v = (*predicted_visible)[static_cast<std::size_t>(name)];
        if (v < config_.min_predicted_visible) {
          char buf[120];
          std::snprintf(buf, sizeof buf, "partly hidden: the arm's model predicts %.0f %% of its face visible (%d pixels)",
                        100 * v, t.observation.pixels);
          t.doubt = buf;
        }
      }
    }
  }
  std::vector<std::optional<Target>>& names = result_.identification.name_of_observation;
  names.assign(n, std::nullopt);
  for (std::size_t k = 0; k < n; ++k) names[k] = result_.targets[k].name;
}

}  // namespace tofarm::targets
