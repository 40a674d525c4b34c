#include "tofarm/objects/object_finder.h"

namespace tofarm::objects {

FindResult FindObjects(const BackgroundModel& background, const tof::Frame& scene, int frames,
                       const ChangeConfig& config, const std::vector<std::uint8_t>& exclude) {
  const ChangeResult changes = DetectChanges(background, scene, frames, config, exclude);
  FindResult result;
  result.changed_fraction = changes.changed_fraction;
  result.reason = changes.reason;
  for (const ChangeSegment& s : changes.segments) {
    std::string why;
    if (auto e = LocateObject(background, scene, s, &why)) {
      result.objects.push_back({"object_" + std::to_string(result.objects.size()), *e});
    } else {
      result.skipped.push_back(std::to_string(s.pixels.size()) + " changed pixels: " + why);
    }
  }
  return result;
}

}  // namespace tofarm::objects
