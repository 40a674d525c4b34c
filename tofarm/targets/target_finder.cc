#include "tofarm/targets/target_finder.h"

#include <stdexcept>
#include <string>

namespace tofarm::targets {

void TargetFinderConfig::Validate() const {
  segmentation.Validate();
  centroid.Validate();
  identification.Validate();
  if (max_targets < 1 || max_targets > 64) {
    throw std::invalid_argument("target finder: max_targets " + std::to_string(max_targets) +
                                " must be in [1, 64]");
  }
}

TargetFinder::TargetFinder(const tof::CameraModel& camera, TargetFinderConfig config)
    : config_((config.Validate(), std::move(config))),
      segmenter_(config_.segmentation),
      estimator_(camera, config_.centroid) {}

const FoundTargets& TargetFinder::Find(const tof::Frame& frame,
                                       const std::optional<std::vector<common::Vector3>>& predicted) {
  segmenter_.Segment(frame, segmentation_);
  result_.threshold = segmentation_.threshold;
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
    if (t.observation.has_position) {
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
      result_.targets[static_cast<std::size_t>(obs)].name = static_cast<Target>(name);
    }
  }
  std::vector<std::optional<Target>>& names = result_.identification.name_of_observation;
  names.assign(n, std::nullopt);
  for (std::size_t k = 0; k < n; ++k) names[k] = result_.targets[k].name;
  return result_;
}

}  // namespace tofarm::targets
