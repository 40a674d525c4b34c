#include "tofarm/objects/object_finder.h"

#include <stdexcept>

namespace tofarm::objects {

FindResult FindObjects(const BackgroundModel& background, const tof::Frame& scene, int frames,
                       const ChangeConfig& config, const ArmVolume* arm) {
  const ChangeResult changes =
      DetectChanges(background, scene, frames, config, arm ? arm->Mask(scene) : std::vector<std::uint8_t>{});
  FindResult result;
  result.changed_fraction = changes.changed_fraction;
  result.reason = changes.reason;
  result.dark_pixels = changes.dark_pixels;
  for (const ChangeSegment& s : changes.segments) {
    std::string why;
    if (auto e = LocateObject(background, scene, s, &why)) {
      FoundObject o;
      o.name = "object_" + std::to_string(result.objects.size());
      o.estimate = *e;
      o.pixels = s.pixels;
      if (arm) {
        for (const int i : s.pixels) {
          const auto k = static_cast<std::size_t>(i);
          if (scene.valid(i) && arm->Clearance({scene.x[k], scene.y[k], scene.z[k]}) < arm->config().touch_distance) {
            ++o.pixels_touching_arm;
          }
        }
      }
      result.objects.push_back(std::move(o));
    } else {
      result.skipped.push_back(std::to_string(s.pixels.size()) + " changed pixels: " + why);
    }
  }
  return result;
}

std::string FindResult::NoObjectReason() const {
  if (!objects.empty()) return "";
  if (dark_pixels == 0) return "no new object";
  return "no new object, but " + std::to_string(dark_pixels) +
         " pixels that the background saw are now below the camera's minimum amplitude: an object too dark "
         "to measure? (raise the integration time or lower the amplitude threshold)";
}

FindResult CaptureAndFind(tof::Camera& camera, const BackgroundModel& background, int frames,
                          const std::string& background_name, const ChangeConfig& config, const ArmVolume* arm, tof::Frame* scene) {
  const tof::Frame f = camera.CaptureAveraged(frames);
  if (f.width != background.width || f.height != background.height) {
    throw std::runtime_error(background_name + ": the background is " + std::to_string(background.width) + "×" +
                             std::to_string(background.height) + " pixels, the camera's frames " +
                             std::to_string(f.width) + "×" + std::to_string(f.height) + ": another camera");
  }
  ChangeConfig c = config;
  c.min_amplitude_counts = camera.model().config().min_amplitude_counts;
  FindResult result = FindObjects(background, f, frames, c, arm);
  if (scene) *scene = f;
  return result;
}

}  // namespace tofarm::objects
