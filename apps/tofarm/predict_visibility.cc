#include "apps/tofarm/predict_visibility.h"

#include <cstdio>
#include <stdexcept>

#include "apps/tofarm/camera_source.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"

namespace tofarm::apps {
namespace {

// A number as text that reads back to the same double ("0.99", "1").
std::string Number(double v) { return common::Json(v).Dump(); }

}  // namespace

void NoteVisibility(const std::optional<VisibilitySetting>& setting,
                    const std::function<void(const std::string& key, const std::string& value)>& note) {
  note("predict_visibility", setting ? "true" : "false");
  if (!setting) return;
  note("predict_visibility_shape", std::string(arm::ShapeKindName(setting->shape)));
  note("min_predicted_visible", Number(setting->min_predicted_visible));
  note("visibility_edge_margin_mm", Number(setting->edge_margin * 1e3));
}

std::optional<VisibilitySetting> NotedVisibility(
    const std::function<std::optional<std::string>(const std::string& key)>& noted, double min_predicted_visible,
    const std::string& where) {
  auto bad = [&](const std::string& key, const std::string& value, const std::string& expected) {
    return std::invalid_argument(where + ": invocation." + key + ": '" + value + "' (expected " + expected + ")");
  };
  const std::optional<std::string> on = noted("predict_visibility");
  if (!on || *on == "false") return std::nullopt;
  if (*on != "true") throw bad("predict_visibility", *on, "true or false");
  VisibilitySetting s;
  s.min_predicted_visible = min_predicted_visible;
  if (const auto shape = noted("predict_visibility_shape")) {
    const std::optional<arm::ShapeKind> kind = arm::ShapeKindFromName(*shape);
    if (!kind) throw bad("predict_visibility_shape", *shape, "al5d or boxes");
    s.shape = *kind;
  }
  auto number = [&](const std::string& key, double low, double high, double& value) {
    const std::optional<std::string> text = noted(key);
    if (!text) return;
    const std::optional<double> v = common::ParseWholeNumber(*text);
    if (!v || !(*v >= low && *v <= high)) {
      throw bad(key, *text, "a number in [" + Number(low) + ", " + Number(high) + "]");
    }
    value = *v;
  };
  number("min_predicted_visible", 0, 1, s.min_predicted_visible);
  double margin_mm = s.edge_margin * 1e3;
  number("visibility_edge_margin_mm", 0, 99, margin_mm);
  s.edge_margin = margin_mm * 1e-3;
  return s;
}

void CheckAgainstRecorded(bool flag, const std::optional<VisibilitySetting>& recorded, const std::string& command,
                          const std::string& dir) {
  if (!flag || recorded) return;
  throw std::invalid_argument(command + " --predict-visibility: the session in " + dir +
                              " was recorded without it, and a replay or a resume decides as the recording did; "
                              "leave out --predict-visibility (or record a new session with it)");
}

std::optional<VisibilitySetting> VisibilityOnRig(Rig& rig, const RigFlags& flags, bool flag,
                                                 const std::string& command, double min_predicted_visible) {
  std::optional<VisibilitySetting> setting;
  if (rig.replaying()) {
    const std::string dir = ParseCameraSpec(flags.camera).directory;
    setting = NotedVisibility([&](const std::string& key) { return rig.Noted(key); }, min_predicted_visible,
                              dir + "/manifest.json");
    CheckAgainstRecorded(flag, setting, command, dir);
  } else if (flag) {
    setting.emplace();
    // A real arm is an AL5D; a simulated one has the scene's kind of shape.
    if (rig.simulation()) setting->shape = rig.simulation()->scene().arm.shape;
    setting->min_predicted_visible = min_predicted_visible;
  }
  NoteVisibility(setting, [&](const std::string& key, const std::string& value) { rig.Note(key, value); });
  return setting;
}

void PrintToolDiscVisibility(const std::optional<VisibilitySetting>& setting, bool as_recorded) {
  if (!setting) return;
  std::printf("tool disc used only where the %s shape is not predicted to hide it (--predict-visibility%s)\n",
              std::string(arm::ShapeKindName(setting->shape)).c_str(), as_recorded ? ", as recorded" : "");
}

}  // namespace tofarm::apps
