#pragma once
/// --predict-visibility (calibrate, goto, pick): leave out the discs the arm's own shape is
/// predicted to hide (targets::PredictDiscVisibility; docs/targets.md, "What the pose
/// predicts"), and how a recorded session keeps the setting in its manifest's invocation, so
/// that its replay and its resume decide as the recording did (docs/formats.md):
///   predict_visibility         "true" or "false"; absent (sessions recorded before
///                              2026-12-25): "false"
///   predict_visibility_shape   with "true": the arm's shape, al5d or boxes
///   min_predicted_visible      with "true": the least visible fraction trusted (absent: 0.99)
///   visibility_edge_margin_mm  with "true": DiscVisibilityConfig::edge_margin, mm (absent: 1)
/// A replay or a resume uses the recorded setting; --predict-visibility given for a session
/// recorded without it is an error naming the conflict (CheckAgainstRecorded).

#include <functional>
#include <optional>
#include <string>

#include "apps/tofarm/rig.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/arm_shape.h"
#include "tofarm/targets/disc_visibility.h"

namespace tofarm::apps {

/// What decides which discs are predicted hidden, but the arm (the session's or the
/// calibration's own).
struct VisibilitySetting {
  arm::ShapeKind shape = arm::ShapeKind::kAl5d;
  double min_predicted_visible = 0.99;
  double edge_margin = targets::DiscVisibilityConfig{}.edge_margin;  ///< m
};

/// Writes `setting` (nullopt: off) as the invocation keys above through `note`.
void NoteVisibility(const std::optional<VisibilitySetting>& setting,
                    const std::function<void(const std::string& key, const std::string& value)>& note);

/// The setting a session's invocation keeps (`noted` gives a key's value, nullopt when absent),
/// nullopt when off; `min_predicted_visible` is the value when its key is absent. Throws
/// std::invalid_argument naming `where` and the key for a value that is not one.
std::optional<VisibilitySetting> NotedVisibility(
    const std::function<std::optional<std::string>(const std::string& key)>& noted, double min_predicted_visible,
    const std::string& where);

/// Throws std::invalid_argument when --predict-visibility was given (`flag`) for the session in
/// `dir`, replayed or resumed by `command`, that was recorded without it (`recorded`).
void CheckAgainstRecorded(bool flag, const std::optional<VisibilitySetting>& recorded, const std::string& command,
                          const std::string& dir);

/// goto and pick: the setting on `rig` (opened with `flags`): a replay's recorded one (checked
/// against `flag` as CheckAgainstRecorded), else with `flag` the arm's shape (a simulated arm:
/// its scene's kind; a real one: the AL5D's) with `min_predicted_visible`; noted in the rig's
/// recording (nothing without --record). nullopt: off.
std::optional<VisibilitySetting> VisibilityOnRig(Rig& rig, const RigFlags& flags, bool flag,
                                                 const std::string& command, double min_predicted_visible);

/// goto's and pick's text output: a line saying the tool disc is used only where `setting`'s
/// shape is not predicted to hide it (`as_recorded`: a replay's setting); nothing for nullopt.
void PrintToolDiscVisibility(const std::optional<VisibilitySetting>& setting, bool as_recorded);

/// Sets `config`'s arm_shape (the setting's kind for `arm`, arm::MakeArmShape), its
/// min_predicted_visible and its visibility's edge_margin: a calib::ProcedureConfig or a
/// motion::GotoConfig. Nothing for nullopt.
template <typename Config>
void ApplyVisibility(const std::optional<VisibilitySetting>& setting, const arm::ArmModel& arm, Config& config) {
  if (!setting) return;
  config.arm_shape = arm::MakeArmShape(setting->shape, arm);
  config.min_predicted_visible = setting->min_predicted_visible;
  config.visibility.edge_margin = setting->edge_margin;
}

}  // namespace tofarm::apps
