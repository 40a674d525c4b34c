#pragma once
/// Reporting new objects for `find-object` and `pick`: their JSON, and in the simulator the
/// truth beside them.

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

/// The nearest object of the simulator's scene to `p_C`, nullopt without a simulation.
std::optional<ObjectTruth> NearestTruth(sim::Simulation* simulation, const common::Vector3& p_C);

/// {"name", "pixels", "p_C_mm" (axis at mid-height), "surface_C_mm", "width_mm", "height_mm",
///  "p_B_mm", "touches_arm", "pixels_touching_arm" (when X_BC is given: with a calibration,
///  whose arm volume the finding used), "truth_C_mm", "error_mm" (when truth is given)}.
common::Json ObjectJson(const objects::FoundObject& o, const std::optional<common::RigidTransform>& X_BC,
                        const std::optional<ObjectTruth>& truth);

}  // namespace tofarm::apps
