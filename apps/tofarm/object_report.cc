#include "apps/tofarm/object_report.h"

#include "apps/tofarm/rig.h"

namespace tofarm::apps {

std::optional<ObjectTruth> NearestTruth(sim::Simulation* simulation, const common::Vector3& p_C) {
  if (!simulation) return std::nullopt;
  const sim::SimTruth truth = simulation->Truth();
  std::optional<ObjectTruth> best;
  for (std::size_t i = 0; i < truth.objects.size(); ++i) {
    const common::Vector3 p = truth.objects[i].X_CO.translation();
    if (!best || (p - p_C).norm() < (best->p_C - p_C).norm()) {
      best = ObjectTruth{truth.objects[i].state.name, static_cast<int>(i), p};
    }
  }
  return best;
}

common::Json ObjectJson(const objects::FoundObject& o, const std::optional<common::RigidTransform>& X_BC,
                        const std::optional<ObjectTruth>& truth) {
  const objects::ObjectEstimate& e = o.estimate;
  common::Json j = common::Json::MakeObject();
  j.Set("name", o.name)
      .Set("pixels", e.pixels)
      .Set("p_C_mm", PointJsonMm(e.axis_C))
      .Set("surface_C_mm", PointJsonMm(e.surface_C))
      .Set("width_mm", e.width * 1e3)
      .Set("height_mm", e.height * 1e3);
  if (X_BC) {
    j.Set("p_B_mm", PointJsonMm(*X_BC * e.axis_C))
        .Set("touches_arm", o.touches_arm())
        .Set("pixels_touching_arm", o.pixels_touching_arm);
  }
  if (truth) {
    j.Set("truth_object", truth->scene_name)
        .Set("truth_C_mm", PointJsonMm(truth->p_C))
        .Set("error_mm", (e.axis_C - truth->p_C).norm() * 1e3)
        .Set("surface_error_mm", (e.surface_C - truth->p_C).norm() * 1e3);
  }
  return j;
}

}  // namespace tofarm::apps
