#pragma once
/// New objects in a scene frame: change detection against the background, then each
/// segment located (change_detection.h, object_location.h). Objects are named object_0,
/// object_1, … largest first.

#include <string>
#include <vector>

#include "tofarm/objects/background_model.h"
#include "tofarm/objects/change_detection.h"
#include "tofarm/objects/object_location.h"

namespace tofarm::objects {

struct FoundObject {
  std::string name;
  ObjectEstimate estimate;
};

struct FindResult {
  std::vector<FoundObject> objects;  ///< largest first
  double changed_fraction = 0;
  /// Why nothing could be compared (another camera pose), empty otherwise. No object and no
  /// reason: the scene is the background.
  std::string reason;
  /// Segments that could not be located, each with its reason.
  std::vector<std::string> skipped;
};

/// Throws std::invalid_argument when the background and the frame differ in size.
FindResult FindObjects(const BackgroundModel& background, const tof::Frame& scene, int frames,
                       const ChangeConfig& config = {}, const std::vector<std::uint8_t>& exclude = {});

}  // namespace tofarm::objects
