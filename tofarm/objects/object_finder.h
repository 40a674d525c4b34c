#pragma once
/// New objects in a scene frame: change detection against the background, then each
/// segment located (change_detection.h, object_location.h). Objects are named object_0,
/// object_1, … largest first. With the arm's volume (arm_volume.h), the pixels inside it are
/// never new, and an object that comes within its touch distance is marked as touching the arm.

#include <string>
#include <vector>

#include "tofarm/objects/arm_volume.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/objects/change_detection.h"
#include "tofarm/objects/object_location.h"
#include "tofarm/tof/camera.h"

namespace tofarm::objects {

struct FoundObject {
  std::string name;
  ObjectEstimate estimate;
  /// Pixels within the arm volume's touch distance (0 without an arm volume).
  int pixels_touching_arm = 0;
  /// The segment's pixel indices (v·width + u), in scan order (the report draws them).
  std::vector<int> pixels;
  bool touches_arm() const { return pixels_touching_arm > 0; }
};

struct FindResult {
  std::vector<FoundObject> objects;  ///< largest first
  double changed_fraction = 0;
  /// Why nothing could be compared (another camera pose), empty otherwise. No object and no
  /// reason: the scene is the background.
  std::string reason;
  /// ChangeResult::dark_pixels: something the camera cannot see (too dark) covers them.
  int dark_pixels = 0;
  /// "no new object", with the dark pixels' hint when there are some; empty when objects were found.
  std::string NoObjectReason() const;
  /// Segments that could not be located, each with its reason.
  std::vector<std::string> skipped;
};

/// Throws std::invalid_argument when the background and the frame differ in size.
FindResult FindObjects(const BackgroundModel& background, const tof::Frame& scene, int frames,
                       const ChangeConfig& config = {}, const ArmVolume* arm = nullptr);

/// Captures `frames` averaged from `camera` and finds the objects in them: what `find-object`,
/// `pick` and the pick study do. Throws std::runtime_error naming `background_name` (its
/// file) when the background's size is not the camera's: another camera. The config's
/// min_amplitude_counts is taken from the camera's model. `scene`, when given, receives the
/// averaged frame the objects were found in.
FindResult CaptureAndFind(tof::Camera& camera, const BackgroundModel& background, int frames,
                          const std::string& background_name, const ChangeConfig& config = {},
                          const ArmVolume* arm = nullptr, tof::Frame* scene = nullptr);

}  // namespace tofarm::objects
