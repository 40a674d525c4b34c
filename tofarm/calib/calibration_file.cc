#include "tofarm/calib/calibration_file.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <stdexcept>

#include "tofarm/common/file_io.h"
#include "tofarm/common/yaml.h"

namespace tofarm::calib {
namespace {

using common::Range;
using common::YamlNode;

// The file's joint keys, in Joint order.
constexpr std::array<const char*, arm::kJointCount> kJointKeys = {"base", "shoulder", "elbow",
                                                                  "wrist", "gripper"};

constexpr double kMm = 1e3;

void EmitServo(YAML::Emitter& out, const arm::ServoMap& map, const ServoCalibration& q) {
  out << YAML::BeginMap;
  out << YAML::Key << "calibrated" << YAML::Value << q.calibrated;
  out << YAML::Key << "channel" << YAML::Value << map.channel;
  out << YAML::Key << "gain_deg_per_us" << YAML::Value << map.gain_deg_per_us;
  out << YAML::Key << "offset_deg" << YAML::Value << map.offset_deg;
  out << YAML::Key << "gain_sigma_deg_per_us" << YAML::Value << q.gain_sigma_deg_per_us;
  out << YAML::Key << "offset_sigma_deg" << YAML::Value << q.offset_sigma_deg;
  out << YAML::Key << "r2" << YAML::Value << q.r2;
  out << YAML::Key << "residual_rms_deg" << YAML::Value << q.residual_rms_deg;
  out << YAML::Key << "points_used" << YAML::Value << q.points_used;
  out << YAML::Key << "rejected" << YAML::Value;
  if (q.rejected.empty()) {
    out << YAML::Flow << YAML::BeginSeq << YAML::EndSeq;
  } else {
    out << YAML::BeginSeq;
    for (const RejectedPoint& p : q.rejected) {
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "pulse_us" << YAML::Value << p.pulse_us
          << YAML::Key << "residual_deg" << YAML::Value << p.residual_deg << YAML::Key
          << "reason" << YAML::Value << p.reason << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  out << YAML::Key << "min_us" << YAML::Value << map.min_us;
  out << YAML::Key << "max_us" << YAML::Value << map.max_us;
  out << YAML::Key << "min_angle_deg" << YAML::Value << map.min_angle_deg;
  out << YAML::Key << "max_angle_deg" << YAML::Value << map.max_angle_deg;
  out << YAML::EndMap;
}

void EmitVector(YAML::Emitter& out, const common::Vector3& v) {
  out << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

// The servo block: the map by the one reader of arm files, scenes and calibrations
// (arm::ReadServoMap), then the calibration's quality keys.
void ReadServo(const YamlNode& node, arm::ServoMap& map, ServoCalibration& q) {
  map = arm::ReadServoMap(node, map);
  q.calibrated = node.Bool("calibrated", false);
  q.gain_sigma_deg_per_us = node.Number("gain_sigma_deg_per_us", 0, common::kNonNegative);
  q.offset_sigma_deg = node.Number("offset_sigma_deg", 0, common::kNonNegative);
  q.r2 = node.Number("r2", 0, Range{-1e9, 1});
  q.residual_rms_deg = node.Number("residual_rms_deg", 0, common::kNonNegative);
  q.points_used = node.Integer("points_used", 0, common::kNonNegative);
  q.rejected.clear();
  for (const YamlNode& r : node.List("rejected")) {
    RejectedPoint p;
    p.pulse_us = r.RequiredNumber("pulse_us", Range{0, 5000});
    p.residual_deg = r.RequiredNumber("residual_deg");
    p.reason = r.String("reason", "");
    q.rejected.push_back(std::move(p));
  }
}

void EmitWorkspace(YAML::Emitter& out, const arm::Workspace& w) {
  auto emit = [&](const char* key, const std::optional<double>& v) {
    out << YAML::Key << key << YAML::Value;
    if (v) {
      out << *v * kMm;
    } else {
      out << YAML::Null;
    }
  };
  out << YAML::BeginMap;
  emit("table_below_base_mm", w.table_below_base);
  emit("behind_base_mm", w.behind_base);
  out << YAML::EndMap;
}

}  // namespace

std::string CalibrationToYaml(const Calibration& c) {
  const arm::ArmGeometry& g = c.arm.geometry;
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kCalibrationFormat;
  if (!c.tofarm_version.empty()) {
    out << YAML::Key << "tofarm_version" << YAML::Value << c.tofarm_version;
  }
  out << YAML::Key << "created" << YAML::Value << c.created;
  out << YAML::Key << "source" << YAML::Value << c.source;
  out << YAML::Key << "arm" << YAML::Value << c.arm.name;
  out << YAML::Key << "elbow_branch" << YAML::Value
      << (c.arm.preferred_branch == arm::ElbowBranch::kUp ? "up" : "down");

  out << YAML::Key << "X_CB" << YAML::Value;
  common::EmitTransform(out, c.X_CB);
  out << YAML::Key << "X_CB_sigma" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rotation_deg" << YAML::Value;
  EmitVector(out, c.X_CB_rotation_sigma_deg);
  out << YAML::Key << "translation_mm" << YAML::Value;
  EmitVector(out, c.X_CB_translation_sigma_mm);
  out << YAML::EndMap;

  out << YAML::Key << "links_mm" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "shoulder_elbow" << YAML::Value << g.shoulder_elbow * kMm;
  out << YAML::Key << "elbow_wrist" << YAML::Value << g.elbow_wrist * kMm;
  out << YAML::Key << "wrist_tool" << YAML::Value << g.wrist_tool * kMm;
  out << YAML::EndMap;
  out << YAML::Key << "target_offset_mm" << YAML::Value << g.target_offset * kMm;
  out << YAML::Key << "target_diameter_mm" << YAML::Value << g.target_diameter * kMm;
  out << YAML::Key << "tool_target_mm" << YAML::Value;
  if (g.tool_target) {
    out << *g.tool_target * kMm;
  } else {
    out << YAML::Null;
  }
  const GeometrySigma& gs = c.geometry_sigma;
  out << YAML::Key << "geometry_sigma" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "refined" << YAML::Value << gs.refined;
  out << YAML::Key << "shoulder_elbow_mm" << YAML::Value << gs.shoulder_elbow_mm;
  out << YAML::Key << "elbow_wrist_mm" << YAML::Value << gs.elbow_wrist_mm;
  out << YAML::Key << "wrist_tool_mm" << YAML::Value << gs.wrist_tool_mm;
  out << YAML::Key << "target_offset_mm" << YAML::Value << gs.target_offset_mm;
  out << YAML::Key << "tool_target_mm" << YAML::Value << gs.tool_target_mm;
  out << YAML::EndMap;

  out << YAML::Key << "workspace" << YAML::Value;
  EmitWorkspace(out, c.arm.workspace);

  out << YAML::Key << "servos" << YAML::Value << YAML::BeginMap;
  for (int j = 0; j < arm::kJointCount; ++j) {
    out << YAML::Key << kJointKeys[j] << YAML::Value;
    EmitServo(out, c.arm.servos[j], c.servos[j]);
  }
  out << YAML::EndMap;

  const RefinementReport& r = c.refinement;
  out << YAML::Key << "refinement" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "converged" << YAML::Value << r.converged;
  out << YAML::Key << "initial_cost" << YAML::Value << r.initial_cost;
  out << YAML::Key << "final_cost" << YAML::Value << r.final_cost;
  out << YAML::Key << "iterations" << YAML::Value << r.iterations;
  out << YAML::Key << "observations" << YAML::Value << r.observations;
  out << YAML::Key << "residual_rms_mm" << YAML::Value << r.residual_rms_mm;
  out << YAML::Key << "residual_max_mm" << YAML::Value << r.residual_max_mm;
  out << YAML::Key << "message" << YAML::Value << r.message;
  out << YAML::Key << "sigma_source" << YAML::Value << r.sigma_source;
  out << YAML::Key << "variance_factor" << YAML::Value << r.variance_factor;
  out << YAML::Key << "weighting" << YAML::Value << r.weighting;
  out << YAML::Key << "bias_floor_mm" << YAML::Value << r.bias_floor_mm;
  out << YAML::Key << "tool_wrist_correlation" << YAML::Value << r.tool_wrist_correlation;
  out << YAML::EndMap;

  const ProcedureReport& p = c.procedure;
  out << YAML::Key << "procedure" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "moves" << YAML::Value << p.moves;
  out << YAML::Key << "captures" << YAML::Value << p.captures;
  out << YAML::Key << "frames_per_capture" << YAML::Value << p.frames_per_capture;
  out << YAML::Key << "frames" << YAML::Value << p.frames;
  out << YAML::Key << "poses_missing_targets" << YAML::Value << p.poses_missing_targets;
  out << YAML::Key << "real_hardware_s" << YAML::Value << p.real_hardware_s;
  if (!p.phases_s.empty()) {
    out << YAML::Key << "phases_s" << YAML::Value << YAML::BeginMap;
    for (const auto& [name, seconds] : p.phases_s) out << YAML::Key << name << YAML::Value << seconds;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;

  out << YAML::Key << "validation" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rms_mm" << YAML::Value << c.validation_rms_mm;
  out << YAML::Key << "max_mm" << YAML::Value << c.validation_max_mm;
  out << YAML::Key << "poses" << YAML::Value << c.validation_poses;
  out << YAML::EndMap;
  if (c.range_error.active()) {
    const tof::RangeCorrection& e = c.range_error;
    out << YAML::Key << "range_error" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "model" << YAML::Value << tof::RangeModelName(e.model);
    out << YAML::Key << "offset_mm" << YAML::Value << e.offset * kMm;
    out << YAML::Key << "cyclic_sin_mm" << YAML::Value << e.cyclic_sin * kMm;
    out << YAML::Key << "cyclic_cos_mm" << YAML::Value << e.cyclic_cos * kMm;
    out << YAML::Key << "period_mm" << YAML::Value << e.period * kMm;
    out << YAML::Key << "sigma_mm" << YAML::Value;
    EmitVector(out, common::Vector3(e.sigma[0], e.sigma[1], e.sigma[2]) * kMm);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  if (!out.good()) {
    throw std::runtime_error("calibration: YAML emitter failed: " + out.GetLastError());
  }
  return std::string(
             "# tofarm calibration (docs/calibration.md). p_C = X_CB * p_B; per servo\n"
             "# angle_deg = offset_deg + gain_deg_per_us * (pulse_us - 1500). Judge it by\n"
             "# validation (poses not used in the fit), each servo's r2 and rejected points,\n"
             "# the 1-sigma values and refinement.converged.\n") +
         out.c_str() + "\n";
}

Calibration CalibrationFromYaml(const std::string& text, const std::string& document_name) {
  const YamlNode root = YamlNode::LoadString(text, document_name);
  const std::string format = root.RequiredString("format");
  if (format != kCalibrationFormat) {
    root.Fail("format", "is \"" + format + "\", expected \"" + kCalibrationFormat + "\"");
  }
  Calibration c;
  c.arm = arm::Al5dPreset();
  c.tofarm_version = root.String("tofarm_version", "");
  c.created = root.String("created", "");
  c.source = root.String("source", "");
  c.arm.name = root.String("arm", c.arm.name);
  c.arm.preferred_branch = root.String("elbow_branch", "up", {"up", "down"}) == "up"
                               ? arm::ElbowBranch::kUp
                               : arm::ElbowBranch::kDown;

  if (!root.Has("X_CB")) root.Fail("X_CB", "is required");
  c.X_CB = common::ReadTransform(root.Map("X_CB"));
  const YamlNode sigma = root.Map("X_CB_sigma");
  c.X_CB_rotation_sigma_deg =
      sigma.Vector("rotation_deg", common::Vector3::Zero(), common::kNonNegative);
  c.X_CB_translation_sigma_mm =
      sigma.Vector("translation_mm", common::Vector3::Zero(), common::kNonNegative);

  arm::ArmGeometry& g = c.arm.geometry;
  if (!root.Has("links_mm")) root.Fail("links_mm", "is required");
  const YamlNode links = root.Map("links_mm");
  g.shoulder_elbow = links.RequiredNumber("shoulder_elbow", common::kPositive) / kMm;
  g.elbow_wrist = links.RequiredNumber("elbow_wrist", common::kPositive) / kMm;
  g.wrist_tool = links.RequiredNumber("wrist_tool", common::kPositive) / kMm;
  g.target_offset = root.RequiredNumber("target_offset_mm", common::kPositive) / kMm;
  g.target_diameter = root.Number("target_diameter_mm", g.target_diameter * kMm,
                                  common::kPositive) /
                      kMm;
  if (!root.Has("tool_target_mm")) {
    root.Fail("tool_target_mm", "is required (a length in mm, or null for three targets)");
  }
  const std::optional<double> tool = root.OptionalNumber("tool_target_mm", common::kPositive);
  g.tool_target = tool ? std::optional<double>(*tool / kMm) : std::nullopt;
  const YamlNode gs = root.Map("geometry_sigma");
  c.geometry_sigma.refined = gs.Bool("refined", false);
  c.geometry_sigma.shoulder_elbow_mm = gs.Number("shoulder_elbow_mm", 0, common::kNonNegative);
  c.geometry_sigma.elbow_wrist_mm = gs.Number("elbow_wrist_mm", 0, common::kNonNegative);
  c.geometry_sigma.wrist_tool_mm = gs.Number("wrist_tool_mm", 0, common::kNonNegative);
  c.geometry_sigma.target_offset_mm = gs.Number("target_offset_mm", 0, common::kNonNegative);
  c.geometry_sigma.tool_target_mm = gs.Number("tool_target_mm", 0, common::kNonNegative);

  if (!root.Has("servos")) root.Fail("servos", "is required");
  const YamlNode servos = root.Map("servos");
  for (int j = 0; j < arm::kJointCount; ++j) {
    const bool positioning = j < arm::kKinematicJointCount;
    if (positioning && !servos.Has(kJointKeys[j])) {
      servos.Fail(kJointKeys[j], "is required (every positioning joint needs its map)");
    }
    ReadServo(servos.Map(kJointKeys[j]), c.arm.servos[j], c.servos[j]);
  }
  arm::CheckDistinctChannels(servos, c.arm.servos);
  arm::ReadWorkspace(root, c.arm.workspace);

  const YamlNode r = root.Map("refinement");
  c.refinement.converged = r.Bool("converged", false);
  c.refinement.initial_cost = r.Number("initial_cost", 0, common::kNonNegative);
  c.refinement.final_cost = r.Number("final_cost", 0, common::kNonNegative);
  c.refinement.iterations = r.Integer("iterations", 0, common::kNonNegative);
  c.refinement.observations = r.Integer("observations", 0, common::kNonNegative);
  c.refinement.residual_rms_mm = r.Number("residual_rms_mm", 0, common::kNonNegative);
  c.refinement.residual_max_mm = r.Number("residual_max_mm", 0, common::kNonNegative);
  c.refinement.message = r.String("message", "");
  c.refinement.sigma_source = r.String("sigma_source", RefinementReport::kResidualScatterSigma);
  if (c.refinement.sigma_source != RefinementReport::kMeasurementNoiseSigma &&
      c.refinement.sigma_source != RefinementReport::kResidualScatterSigma) {
    r.Fail("sigma_source", std::string("must be ") + RefinementReport::kMeasurementNoiseSigma + " or " +
                               RefinementReport::kResidualScatterSigma + ", not '" + c.refinement.sigma_source + "'");
  }
  c.refinement.variance_factor = r.Number("variance_factor", 0, common::kNonNegative);
  c.refinement.weighting = r.String("weighting", "isotropic");
  if (c.refinement.weighting != "isotropic" && c.refinement.weighting != "covariance") {
    r.Fail("weighting", "must be isotropic or covariance, not '" + c.refinement.weighting + "'");
  }
  c.refinement.bias_floor_mm = r.Number("bias_floor_mm", 0, common::kNonNegative);
  c.refinement.tool_wrist_correlation = r.Number("tool_wrist_correlation", 0, {0, 1});

  const YamlNode p = root.Map("procedure");
  c.procedure.moves = p.Integer("moves", 0, common::kNonNegative);
  c.procedure.captures = p.Integer("captures", 0, common::kNonNegative);
  c.procedure.frames_per_capture = p.Integer("frames_per_capture", 0, common::kNonNegative);
  c.procedure.frames = p.Integer("frames", 0, common::kNonNegative);
  c.procedure.poses_missing_targets =
      p.Integer("poses_missing_targets", 0, common::kNonNegative);
  c.procedure.real_hardware_s = p.Number("real_hardware_s", 0, common::kNonNegative);
  const YamlNode phases = p.Map("phases_s");
  for (const std::string& name : kProcedurePhases) {
    if (const auto seconds = phases.OptionalNumber(name, common::kNonNegative)) {
      c.procedure.phases_s.push_back({name, *seconds});
    }
  }

  if (!root.Has("validation")) root.Fail("validation", "is required");
  const YamlNode v = root.Map("validation");
  c.validation_rms_mm = v.RequiredNumber("rms_mm", common::kNonNegative);
  c.validation_max_mm = v.RequiredNumber("max_mm", common::kNonNegative);
  if (!v.Has("poses")) v.Fail("poses", "is required");
  c.validation_poses = v.Integer("poses", 0, common::kNonNegative);
  if (root.Has("range_error")) {
    // Optional (files before issue #19 have none: no correction).
    const YamlNode e = root.Map("range_error");
    tof::RangeCorrection& rc = c.range_error;
    rc.model = tof::ParseRangeModel(e.String("model", "none", {"none", "offset", "cyclic"}));
    const Range bound{-1000, 1000};
    rc.offset = e.Number("offset_mm", 0, bound) / kMm;
    if (rc.model == tof::RangeModel::kCyclic) {
      rc.cyclic_sin = e.Number("cyclic_sin_mm", 0, bound) / kMm;
      rc.cyclic_cos = e.Number("cyclic_cos_mm", 0, bound) / kMm;
    } else {
      for (const char* key : {"cyclic_sin_mm", "cyclic_cos_mm"}) {
        if (e.Number(key, 0, bound) != 0) e.Fail(key, "must be 0 unless model is cyclic");
      }
    }
    if (rc.model == tof::RangeModel::kNone && rc.offset != 0) e.Fail("offset_mm", "must be 0 when model is none");
    rc.period = e.Number("period_mm", rc.period * kMm, Range{10, 1e5}) / kMm;
    const common::Vector3 sigma = e.Vector("sigma_mm", common::Vector3::Zero(), common::kNonNegative) / kMm;
    for (int i = 0; i < tof::kRangeErrorParameters; ++i) rc.sigma[i] = sigma[i];
  }
  root.CheckAllKeysUsed();
  return c;
}

Calibration LoadCalibration(const std::filesystem::path& path) {
  return CalibrationFromYaml(common::ReadFile(path), path.string());
}

void SaveCalibration(const Calibration& calibration, const std::filesystem::path& path) {
  common::WriteFileAtomically(path, CalibrationToYaml(calibration));
}

}  // namespace tofarm::calib
