#include "tofarm/report/comparison.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "tofarm/common/units.h"
#include "tofarm/common/yaml.h"
#include "tofarm/report/html_report.h"

namespace tofarm::report {
namespace {

using common::Json;
using common::Vector3;

Json Numbers3(const Vector3& v) { return Json(Json::Array{v.x(), v.y(), v.z()}); }

Json SideJson(const CalibrationSummary& s) {
  Json refusals = Json::MakeArray();
  for (const std::string& r : s.refusals) refusals.Push(r);
  Json gates = GatesJson(s.gates);
  Json truth;
  if (s.truth) {
    truth = Json::MakeObject()
                .Set("poses", s.truth->poses)
                .Set("tcp_rms_mm", s.truth->tcp_rms_mm)
                .Set("tcp_max_mm", s.truth->tcp_max_mm)
                .Set("base_point_error_mm", s.truth->base_point_error_mm)
                .Set("base_axis_error_deg", s.truth->base_axis_error_deg);
  }
  return Json::MakeObject()
      .Set("name", s.name)
      .Set("method", s.method)
      .Set("source", s.source)
      .Set("created", s.created)
      .Set("accepted", s.accepted)
      .Set("refusals", refusals)
      .Set("base_point_C_mm", Numbers3(s.p_CB_mm))
      .Set("base_point_sigma_mm", Numbers3(s.p_CB_sigma_mm))
      .Set("fit_residual_rms_mm", s.fit_residual_rms_mm)
      .Set("fit_observations", s.fit_observations)
      .Set("validation_rms_mm", s.validation_rms_mm)
      .Set("validation_max_mm", s.validation_max_mm)
      .Set("captures", s.captures)
      .Set("real_hardware_s", s.real_hardware_s)
      .Set("gates", gates)
      .Set("truth", truth);
}

}  // namespace

CalibrationSummary SummarizeCalibrationResults(const std::string& text, const std::string& name) {
  ParseCalibrationResults(text, name);  // the strict reader: format, every key and type
  const common::YamlNode root = common::YamlNode::LoadString(text, name);
  CalibrationSummary s;
  s.name = name;
  const common::YamlNode provenance = root.Map("provenance");
  s.source = provenance.RequiredString("source");
  s.created = provenance.RequiredString("created");
  s.method = root.Has("method") ? root.RequiredString("method", {"discs", "markerless"}) : CalibrationMethod(s.source);
  s.accepted = root.Bool("accepted", false);
  for (const common::YamlNode& r : root.List("refusals")) s.refusals.push_back(r.raw().Scalar());
  s.p_CB_mm = root.RequiredVector("base_point_C_mm");
  s.p_CB_sigma_mm = root.RequiredVector("base_point_sigma_mm");
  if (root.Has("R_CB")) {
    const common::Matrix3 R = root.RequiredMatrix3("R_CB");
    if (!((R.transpose() * R - common::Matrix3::Identity()).cwiseAbs().maxCoeff() < 1e-6) ||
        !(std::abs(R.determinant() - 1) < 1e-6)) {
      root.Fail("R_CB", "not a rotation (orthonormal rows, determinant +1, within 1e-6)");
    }
    s.R_CB = R;
  }
  for (const common::YamlNode& v : root.List("servos")) {
    CalibrationSummary::Servo servo;
    servo.joint = v.RequiredString("joint");
    servo.calibrated = v.Bool("calibrated", false);
    servo.gain_deg_per_us = v.RequiredNumber("gain_deg_per_us");
    servo.gain_sigma_deg_per_us = v.RequiredNumber("gain_sigma_deg_per_us");
    servo.offset_deg = v.RequiredNumber("offset_deg");
    servo.offset_sigma_deg = v.RequiredNumber("offset_sigma_deg");
    s.servos.push_back(servo);
  }
  for (const common::YamlNode& g : root.List("gates")) {
    s.gates.push_back({g.RequiredString("name"), g.RequiredNumber("value"), g.RequiredNumber("bar"),
                       g.Bool("at_most", true), g.RequiredString("unit"), g.Bool("pass", false)});
  }
  const common::YamlNode refinement = root.Map("refinement");
  s.fit_residual_rms_mm = refinement.RequiredNumber("residual_rms_mm");
  s.fit_observations = static_cast<int>(refinement.RequiredNumber("observations"));
  s.validation_rms_mm = root.RequiredNumber("validation_rms_mm");
  s.validation_max_mm = root.RequiredNumber("validation_max_mm");
  const common::YamlNode procedure = root.Map("procedure");
  s.captures = static_cast<int>(procedure.RequiredNumber("captures"));
  s.real_hardware_s = procedure.RequiredNumber("real_hardware_s");
  return s;
}

TruthFigures SummarizeEvaluation(const std::string& text, const std::string& name) {
  ParseEvaluation(text, name);
  const common::YamlNode root = common::YamlNode::LoadString(text, name);
  TruthFigures t;
  t.poses = static_cast<int>(root.RequiredNumber("poses"));
  t.tcp_rms_mm = root.RequiredNumber("tcp_rms_mm");
  t.tcp_max_mm = root.RequiredNumber("tcp_max_mm");
  t.base_point_error_mm = root.RequiredNumber("base_point_error_mm");
  t.base_axis_error_deg = root.RequiredNumber("base_axis_error_deg");
  return t;
}

Json CompareCalibrations(const CalibrationSummary& a, const CalibrationSummary& b) {
  if (a.servos.size() != b.servos.size()) {
    throw std::invalid_argument("report: " + a.name + " has " + std::to_string(a.servos.size()) + " servos, " + b.name +
                                " " + std::to_string(b.servos.size()) + ": not the same arm's calibrations");
  }
  Json servos = Json::MakeArray();
  for (std::size_t i = 0; i < a.servos.size(); ++i) {
    const CalibrationSummary::Servo& sa = a.servos[i];
    const CalibrationSummary::Servo& sb = b.servos[i];
    if (sa.joint != sb.joint) {
      throw std::invalid_argument("report: servo " + std::to_string(i + 1) + " is '" + sa.joint + "' in " + a.name +
                                  " but '" + sb.joint + "' in " + b.name);
    }
    const double gain_difference = sb.gain_deg_per_us - sa.gain_deg_per_us;
    servos.Push(Json::MakeObject()
                    .Set("joint", sa.joint)
                    .Set("calibrated", Json(Json::Array{sa.calibrated, sb.calibrated}))
                    .Set("gain_deg_per_us", Json(Json::Array{sa.gain_deg_per_us, sb.gain_deg_per_us}))
                    .Set("gain_sigma_deg_per_us", Json(Json::Array{sa.gain_sigma_deg_per_us, sb.gain_sigma_deg_per_us}))
                    .Set("offset_deg", Json(Json::Array{sa.offset_deg, sb.offset_deg}))
                    .Set("offset_sigma_deg", Json(Json::Array{sa.offset_sigma_deg, sb.offset_sigma_deg}))
                    .Set("gain_difference_deg_per_us", gain_difference)
                    .Set("gain_difference_percent",
                         sa.gain_deg_per_us != 0 ? Json(100 * gain_difference / sa.gain_deg_per_us) : Json())
                    .Set("offset_difference_deg", sb.offset_deg - sa.offset_deg));
  }
  const Vector3 d = b.p_CB_mm - a.p_CB_mm;
  Json rotation;
  if (a.R_CB && b.R_CB) {
    const Eigen::AngleAxisd turn(a.R_CB->transpose() * *b.R_CB);
    rotation = Json(common::RadToDeg(turn.angle()));
  }
  return Json::MakeObject()
      .Set("a", SideJson(a))
      .Set("b", SideJson(b))
      .Set("X_CB", Json::MakeObject()
                       .Set("translation_difference_mm", Numbers3(d))
                       .Set("translation_distance_mm", d.norm())
                       .Set("rotation_difference_deg", rotation))
      .Set("servos", servos)
      .Set("tcp_rms_difference_mm", a.truth && b.truth ? Json(b.truth->tcp_rms_mm - a.truth->tcp_rms_mm) : Json());
}

}  // namespace tofarm::report
