// tofarm::targets in Python: find_targets on one frame or many (the GIL released).
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "python/bindings.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/targets/target_finder.h"

namespace tofarm::python {
namespace {

// The result names are those of `tofarm targets --json` (p_C_mm, sigma_mm, pixel, pixels,
// nan_pixels, name) plus the C++ fields in metres (p_C, sigma_C).
py::dict TargetsDict(const targets::FoundTargets& found) {
  py::list list;
  for (const targets::FoundTarget& t : found.targets) {
    const targets::TargetObservation& o = t.observation;
    py::dict d;
    d["name"] = t.name ? py::object(py::str(std::string(arm::TargetName(*t.name)))) : py::none();
    py::array_t<double> pixel(2);
    pixel.mutable_at(0) = o.pixel.x();
    pixel.mutable_at(1) = o.pixel.y();
    d["pixel"] = pixel;
    d["p_C_mm"] = VectorArray(o.p_C, 1e3);
    d["sigma_mm"] = VectorArray(o.sigma_C, 1e3);
    d["p_C"] = VectorArray(o.p_C);
    d["sigma_C"] = VectorArray(o.sigma_C);
    d["pixels"] = o.pixels;
    d["nan_pixels"] = o.nan_pixels;
    d["peak_amplitude"] = o.peak_amplitude;
    d["has_position"] = o.has_position;
    list.append(d);
  }
  py::dict out;
  out["targets"] = list;
  out["identified"] = found.identification.identified();
  out["reason"] = found.identification.reason;
  out["rms_separation_error_mm"] = found.identification.rms_separation_error * 1e3;
  out["threshold"] = found.threshold;
  out["components"] = found.components;
  return out;
}

}  // namespace

void BindTargets(py::module_& m) {
  m.def(
      "find_targets",
      [](py::object frames, const tof::CameraModel* camera, const arm::ArmModel* arm,
         const PyScene* scene, std::optional<double> threshold, const std::string& threshold_method,
         const std::string& centroid_method) -> py::object {
        targets::TargetFinderConfig config;
        config.segmentation.threshold = threshold;
        config.segmentation.method = targets::ThresholdMethodFromName(threshold_method);
        config.centroid.method = targets::CentroidMethodFromName(centroid_method);
        // As `tofarm targets`: the arm's joint separations name the targets; a scene also gives
        // its camera, modulation frequency and common-mode range jitter.
        const arm::ArmModel preset = arm::Al5dPreset();
        const arm::ArmGeometry& g = arm     ? arm->geometry
                                    : scene ? scene->scene.arm.model.geometry
                                            : preset.geometry;
        config.identification.separations.shoulder_elbow = g.shoulder_elbow;
        config.identification.separations.elbow_wrist = g.elbow_wrist;
        config.identification.separations.wrist_tool = g.tool_target;
        std::optional<tof::CameraModel> scene_camera;
        if (scene) {
          config.centroid.modulation_frequency_hz =
              scene->scene.camera.model.modulation_frequency_hz;
          config.centroid.common_mode_range_sigma =
              scene->scene.camera.sensor.range_jitter_mm * 1e-3;
          if (!camera) scene_camera.emplace(scene->scene.camera.model);
        }
        const tof::CameraModel& model = camera         ? *camera
                                        : scene_camera ? *scene_camera
                                                       : Sr4000Camera();

        const bool one = py::isinstance<tof::Frame>(frames);
        const std::vector<const tof::Frame*> list =
            one ? std::vector<const tof::Frame*>{frames.cast<const tof::Frame*>()}
                : frames.cast<std::vector<const tof::Frame*>>();
        targets::TargetFinder finder(model, config);
        std::vector<targets::FoundTargets> found;
        found.reserve(list.size());
        {
          py::gil_scoped_release release;
          for (const tof::Frame* f : list) found.push_back(finder.Find(*f));
        }
        if (one) return TargetsDict(found.front());
        py::list out;
        for (const targets::FoundTargets& f : found) out.append(TargetsDict(f));
        return out;
      },
      py::arg("frames"), py::kw_only(), py::arg("camera") = nullptr, py::arg("arm") = nullptr,
      py::arg("scene") = nullptr, py::arg("threshold") = py::none(),
      py::arg("threshold_method") = "far-above-background",
      py::arg("centroid_method") = "plane-area",
      "Segments, centroids and names the targets of a Frame (a dict) or of a list of Frames (a "
      "list of dicts; one finder, the GIL released). Each target: name (or None), pixel (u, v), "
      "p_C_mm and sigma_mm in frame C (as `tofarm targets --json`), p_C and sigma_C in metres, "
      "pixels, nan_pixels. camera: default the scene's or the SR4000's; arm: whose joint "
      "separations name the targets (default the scene's arm or the AL5D preset); threshold: "
      "amplitude threshold, None for automatic. ValueError for a bad setting or a frame whose "
      "size is not the camera's.");
}

}  // namespace tofarm::python
