#pragma once
/// Finding new objects for `find-object` and `pick`: the averaged scene frame, the objects
/// against the background, their JSON, and in the simulator the truth beside them.

#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/common/json.h"
#include "tofarm/objects/object_finder.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/tof/camera.h"

namespace tofarm::apps {

/// The simulator's truth for a found object: the nearest scene object's centre (C).
struct ObjectTruth {
  std::string scene_name;
  int index = -1;  ///< in the scene's objects
  common::Vector3 p_C = common::Vector3::Zero();
};

/// Waits for the scene to settle (0.5 s), captures `frames` averaged and finds the objects.
/// Throws std::runtime_error naming the background file when it does not match the camera.
objects::FindResult FindObjectsNow(tof::Camera& camera, const objects::BackgroundModel& background,
                                   int frames, const std::string& background_file);

/// The nearest object of the simulator's scene to `p_C`, nullopt without a simulation.
std::optional<ObjectTruth> NearestTruth(sim::Simulation* simulation, const common::Vector3& p_C);

/// {"name", "pixels", "p_C_mm" (axis at mid-height), "surface_C_mm", "width_mm", "height_mm",
///  "p_B_mm" (when X_BC is given), "truth_C_mm", "error_mm" (when truth is given)}.
common::Json ObjectJson(const objects::FoundObject& o, const std::optional<common::RigidTransform>& X_BC,
                        const std::optional<ObjectTruth>& truth);

}  // namespace tofarm::apps
