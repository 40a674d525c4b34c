#include "tofarm/report/html_report.h"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "tofarm/common/file_io.h"
#include "tofarm/common/yaml.h"
#include "tofarm/report/report_assets.h"
#include "tofarm/report/results.h"

namespace tofarm::report {
namespace {

using common::Json;

// What a key's value must be. The inputs are JSON (read by yaml-cpp, whose structural
// guards common::YamlNode applies); the schema names every key, so an unknown one is an error.
struct Field;
struct Schema {
  enum class Kind { kNumber, kString, kBool, kList, kObject, kAny };
  Kind kind = Kind::kNumber;
  bool nullable = false;
  std::vector<Field> fields;  // kObject (a vector of an incomplete type: allowed since C++17)
  std::vector<bool> required;                          // kObject, per field
  std::shared_ptr<Schema> element;                     // kList
  std::vector<std::string> allowed;                    // kString: the values allowed (none: any)
};
// One key of an object and its value's schema. Not a std::pair: a pair of an incomplete
// Schema cannot be instantiated inside Schema (Clang's libstdc++ checks refuse it).
struct Field {
  std::string first;
  Schema second;
};

Schema Of(Schema::Kind kind) {
  Schema s;
  s.kind = kind;
  return s;
}
Schema Num() { return Of(Schema::Kind::kNumber); }
Schema Str() { return Of(Schema::Kind::kString); }
Schema Bool() { return Of(Schema::Kind::kBool); }
Schema Nullable(Schema s) {
  s.nullable = true;
  return s;
}
Schema ListOf(Schema element) {
  Schema s = Of(Schema::Kind::kList);
  s.element = std::make_shared<Schema>(std::move(element));
  return s;
}
Schema Exactly(std::string value) {
  Schema s = Of(Schema::Kind::kString);
  s.allowed = {std::move(value)};
  return s;
}
Schema OneOf(std::vector<std::string> values) {
  Schema s = Of(Schema::Kind::kString);
  s.allowed = std::move(values);
  return s;
}
// An object; keys prefixed with '?' are optional.
Schema Obj(std::vector<std::pair<std::string, Schema>> fields) {
  Schema s = Of(Schema::Kind::kObject);
  for (auto& [key, value] : fields) {
    const bool optional = !key.empty() && key[0] == '?';
    s.fields.push_back(Field{optional ? key.substr(1) : key, std::move(value)});
    s.required.push_back(!optional);
  }
  return s;
}
Schema Point() { return Nullable(ListOf(Num())); }
// Targets by name, each a point or null (three-target arms have no tool).
Schema TargetMap() {
  return Obj({{"shoulder", Point()}, {"elbow", Point()}, {"wrist", Point()}, {"?tool", Point()}});
}
Schema NumberMap() {
  return Obj({{"shoulder", Nullable(Num())}, {"elbow", Nullable(Num())}, {"wrist", Nullable(Num())},
              {"?tool", Nullable(Num())}});
}
Schema ProvenanceSchema() {
  return Obj({{"tofarm_version", Str()}, {"created", Str()}, {"source", Str()}, {"command_line", Str()}});
}

Schema CalibrationSchema() {
  const Schema servo = Obj({{"joint", Str()}, {"calibrated", Bool()}, {"gain_deg_per_us", Num()},
                            {"gain_sigma_deg_per_us", Num()}, {"offset_deg", Num()}, {"offset_sigma_deg", Num()},
                            {"r2", Num()}, {"residual_rms_deg", Num()}, {"points_used", Num()}, {"rejected", Num()}});
  const Schema gate = Obj({{"name", Str()}, {"value", Num()}, {"bar", Num()}, {"at_most", Bool()}, {"unit", Str()},
                           {"pass", Bool()}});
  const Schema point = Obj({{"pulse_us", Num()}, {"angle_deg", Num()}, {"residual_deg", Nullable(Num())},
                            {"kept", Bool()}, {"reason", Nullable(Str())}});
  const Schema sweep = Obj({{"joint", Str()}, {"gain_deg_per_us", Num()}, {"offset_deg", Num()}, {"r2", Num()},
                            {"residual_rms_deg", Num()}, {"points", ListOf(point)}});
  const Schema pose = Obj({{"index", Num()}, {"role", Str()}, {"swept", Nullable(Str())}, {"pulse_us", ListOf(Num())},
                           {"targets_C_mm", TargetMap()}});
  const Schema validation = Obj({{"index", Num()}, {"pulse_us", ListOf(Num())}, {"measured_C_mm", TargetMap()},
                                 {"predicted_C_mm", TargetMap()}, {"error_mm", NumberMap()}});
  const Schema circle = Obj({{"center_C_mm", ListOf(Num())}, {"normal_C", ListOf(Num())}, {"radius_mm", Num()},
                             {"rms_mm", Num()}});
  const Schema axis = Nullable(Obj({{"point_C_mm", ListOf(Num())}, {"direction_C", ListOf(Num())},
                                    {"center_rms_mm", Num()}, {"circles", ListOf(circle)}}));
  const Schema found = Obj({{"name", Nullable(Str())}, {"u", Num()}, {"v", Num()}, {"pixels", Num()},
                            {"p_C_mm", Point()}, {"doubt", Nullable(Str())}});
  const Schema capture = Nullable(Obj({{"pose", Num()}, {"role", Str()}, {"width", Num()}, {"height", Num()},
                                       {"amplitude_png", Str()}, {"threshold", Num()}, {"range_png", Str()},
                                       {"range_min_m", Nullable(Num())}, {"range_max_m", Nullable(Num())},
                                       {"targets", ListOf(found)}}));
  return Obj({{"format", Exactly(kCalibrationResultsFormat)},
              {"provenance", ProvenanceSchema()},
              {"accepted", Bool()},
              {"refusals", ListOf(Str())},
              // method and R_CB are optional: older results files lack them.
              {"?method", OneOf({"discs", "markerless"})},
              {"servos", ListOf(servo)},
              {"base_point_C_mm", ListOf(Num())},
              {"?R_CB", ListOf(ListOf(Num()))},
              {"base_point_sigma_mm", ListOf(Num())},
              {"rotation_sigma_deg", ListOf(Num())},
              {"geometry", ListOf(Obj({{"name", Str()}, {"value_mm", Num()}, {"sigma_mm", Num()}}))},
              {"gates", ListOf(gate)},
              {"refinement", Obj({{"converged", Bool()}, {"iterations", Num()}, {"initial_cost", Num()},
                                  {"final_cost", Num()}, {"observations", Num()}, {"residual_rms_mm", Num()},
                                  {"residual_max_mm", Num()}, {"?sigma_source", Str()},
                                  {"?variance_factor", Num()}})},
              {"validation_rms_mm", Num()},
              {"validation_max_mm", Num()},
              // frames, phases and simulated_s are optional: older results files lack them.
              {"procedure", Obj({{"moves", Num()}, {"captures", Num()}, {"frames_per_capture", Num()},
                                 {"?frames", Num()}, {"poses_missing_targets", Num()},
                                 {"real_hardware_s", Num()}, {"skipped", ListOf(Str())},
                                 {"?phases", ListOf(Obj({{"phase", Str()}, {"poses", Num()}, {"moves", Num()},
                                                         {"move_s", Num()}, {"settle_s", Num()},
                                                         {"frames", Num()}, {"capture_s", Num()},
                                                         {"real_hardware_s", Num()}}))},
                                 {"?simulated_s", Num()}})},
              {"sweeps", ListOf(sweep)},
              {"poses", ListOf(pose)},
              {"base_axis", axis},
              {"validation", ListOf(validation)},
              {"capture", capture}});
}

Schema EvaluationSchema() {
  return Obj({{"poses", Num()},
              {"?moves", Str()},
              {"tcp_rms_mm", Num()},
              {"tcp_max_mm", Num()},
              {"tcp_errors_mm", ListOf(Num())},
              {"servos", ListOf(Obj({{"joint", Str()}, {"calibrated", Bool()}, {"gain_error_percent", Num()},
                                     {"offset_error_deg", Num()}}))},
              {"base_point_error_mm", Num()},
              {"base_axis_error_deg", Num()}});
}

Schema PickSchema() {
  const Schema pulses = Obj({{"base", Num()}, {"shoulder", Num()}, {"elbow", Num()}, {"wrist", Num()},
                             {"gripper", Num()}});
  const Schema object = Obj({{"name", Str()}, {"pixels", Num()}, {"p_C_mm", ListOf(Num())},
                             {"surface_C_mm", ListOf(Num())}, {"width_mm", Num()}, {"height_mm", Num()},
                             {"?p_B_mm", ListOf(Num())}, {"?touches_arm", Bool()}, {"?pixels_touching_arm", Num()},
                             {"?truth_object", Str()}, {"?truth_C_mm", ListOf(Num())}, {"?error_mm", Num()},
                             {"?surface_error_mm", Num()}});
  const Schema result = Obj({{"found", Bool()}, {"?object", object}, {"?mode", Str()}, {"?approach", Str()},
                             {"grasped", Nullable(Bool())}, {"?held", Nullable(Bool())},
                             {"?lifted_mm", Nullable(Num())}, {"?off_table", Nullable(Bool())},
                             {"?pushed_mm", Nullable(Num())},
                             {"?phases", ListOf(Obj({{"name", Str()}, {"pulse_us", pulses}, {"time_s", Num()}}))},
                             {"?moves", Num()}, {"?real_hardware_s", Num()}, {"?wall_s", Num()}, {"?rig", Str()},
                             {"?predicted_visibility", Nullable(Str())}, {"reason", Nullable(Str())}});
  const Schema found = Obj({{"name", Str()}, {"pixels", Num()}, {"box_px", ListOf(Num())},
                            {"axis_px", Nullable(ListOf(Num()))}, {"surface_px", Nullable(ListOf(Num()))},
                            {"axis_C_mm", ListOf(Num())}, {"width_mm", Num()}, {"height_mm", Num()}});
  const Schema capture = Obj({{"width", Num()}, {"height", Num()}, {"amplitude_png", Str()}, {"mask_png", Str()},
                              {"changed_fraction", Num()}, {"range_png", Str()}, {"range_min_m", Nullable(Num())},
                              {"range_max_m", Nullable(Num())}, {"objects", ListOf(found)}});
  return Obj({{"format", Exactly(kPickResultsFormat)},
              {"provenance", ProvenanceSchema()},
              {"result", result},
              {"capture", capture}});
}

const char* KindName(Schema::Kind kind) {
  switch (kind) {
    case Schema::Kind::kNumber:
      return "a number";
    case Schema::Kind::kString:
      return "a string";
    case Schema::Kind::kBool:
      return "true or false";
    case Schema::Kind::kList:
      return "a list";
    case Schema::Kind::kObject:
      return "an object";
    case Schema::Kind::kAny:
      return "a value";
  }
  return "?";
}

Json Walk(const YAML::Node& node, const Schema& schema, const std::string& doc, const std::string& path) {
  auto fail = [&](const std::string& what) -> Json {
    throw std::invalid_argument((path.empty() ? doc : doc + ": " + path) + ": " + what);
  };
  if (node.IsNull()) {
    if (schema.nullable) return Json();
    return fail(std::string("expected ") + KindName(schema.kind) + ", got null");
  }
  const bool quoted = node.IsScalar() && node.Tag() == "!";
  switch (schema.kind) {
    case Schema::Kind::kNumber: {
      if (!node.IsScalar() || quoted) return fail("expected a number");
      const std::string& s = node.Scalar();
      double v = 0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || end != s.data() + s.size()) return fail("expected a number, got '" + s + "'");
      return Json(v);
    }
    case Schema::Kind::kString: {
      if (!node.IsScalar() || !quoted) return fail("expected a string");
      if (!schema.allowed.empty() &&
          std::find(schema.allowed.begin(), schema.allowed.end(), node.Scalar()) == schema.allowed.end()) {
        std::string expected;
        for (std::size_t i = 0; i < schema.allowed.size(); ++i) {
          expected += (i == 0 ? "'" : i + 1 == schema.allowed.size() ? " or '" : ", '") + schema.allowed[i] + "'";
        }
        return fail("is '" + node.Scalar() + "', expected " + expected);
      }
      return Json(node.Scalar());
    }
    case Schema::Kind::kBool: {
      if (!node.IsScalar() || quoted || (node.Scalar() != "true" && node.Scalar() != "false")) {
        return fail("expected true or false");
      }
      return Json(node.Scalar() == "true");
    }
    case Schema::Kind::kList: {
      if (!node.IsSequence()) return fail("expected a list");
      Json out = Json::MakeArray();
      for (std::size_t i = 0; i < node.size(); ++i) {
        out.Push(Walk(node[i], *schema.element, doc, path + "[" + std::to_string(i) + "]"));
      }
      return out;
    }
    case Schema::Kind::kObject: {
      if (!node.IsMap()) return fail("expected an object");
      // A file without its `format` is another kind of file: say so before its keys.
      for (std::size_t i = 0; i < schema.fields.size(); ++i) {
        if (schema.fields[i].first == "format" && schema.required[i] && !node["format"].IsDefined()) {
          throw std::invalid_argument(doc + ": format: missing (expected '" + schema.fields[i].second.allowed.at(0) +
                                      "')");
        }
      }
      for (const auto& kv : node) {
        const std::string key = kv.first.Scalar();
        bool known = false;
        for (const auto& f : schema.fields) known = known || f.first == key;
        if (!known) return fail("unknown key '" + key + "'");
      }
      Json out = Json::MakeObject();
      for (std::size_t i = 0; i < schema.fields.size(); ++i) {
        const auto& [key, field] = schema.fields[i];
        const std::string child = path.empty() ? key : path + "." + key;
        const YAML::Node value = node[key];
        if (!value.IsDefined()) {
          if (schema.required[i]) {
            throw std::invalid_argument(doc + ": " + child + ": missing");
          }
          continue;
        }
        out.Set(key, Walk(value, field, doc, child));
      }
      return out;
    }
    case Schema::Kind::kAny:
      break;
  }
  return fail("unexpected schema");
}

Json Parse(const std::string& text, const std::string& name, const Schema& schema, const char* hint) {
  // YamlNode's guards: size, alias bombs, nesting, repeated keys; then the schema.
  const common::YamlNode root = common::YamlNode::LoadString(text, name);
  if (root.raw().IsMap() && root.raw()["format"].IsDefined() && root.raw()["format"].IsScalar()) {
    const std::string format = root.raw()["format"].Scalar();
    if (format == "tofarm-calibration/1") {
      throw std::invalid_argument(name + ": is a calibration file (tofarm-calibration/1); the report needs the run's " +
                                  std::string(hint));
    }
  }
  return Walk(root.raw(), schema, name, "");
}

// JSON text safe inside <script>: "</" would end the element.
std::string ScriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (std::size_t i = 0; i < json.size(); ++i) {
    if (json[i] == '<') {
      out += "\\u003c";
    } else {
      out += json[i];
    }
  }
  return out;
}

}  // namespace

Json ParseCalibrationResults(const std::string& text, const std::string& name) {
  return Parse(text, name, CalibrationSchema(), "results: tofarm calibrate --results FILE");
}
Json ParseEvaluation(const std::string& text, const std::string& name) {
  return Parse(text, name, EvaluationSchema(), "evaluation: tofarm evaluate --json > FILE");
}
Json ParsePickResults(const std::string& text, const std::string& name) {
  return Parse(text, name, PickSchema(), "pick results: tofarm pick --results FILE");
}
Json ReadCalibrationResults(const std::filesystem::path& path) {
  return ParseCalibrationResults(common::ReadFile(path), path.string());
}
Json ReadEvaluation(const std::filesystem::path& path) { return ParseEvaluation(common::ReadFile(path), path.string()); }
Json ReadPickResults(const std::filesystem::path& path) { return ParsePickResults(common::ReadFile(path), path.string()); }

std::string LoadChartJs(const std::string& override_path) {
  std::string path = override_path;
  std::string how = "--chart-js";
  if (path.empty()) {
    if (const char* env = std::getenv("TOFARM_CHART_JS"); env && *env) {
      path = env;
      how = "TOFARM_CHART_JS";
    } else {
      path = kChartJsDefaultPath;
      how = "the built-in path";
    }
  }
  std::string text;
  try {
    text = common::ReadFile(path);
  } catch (const std::exception&) {
    throw std::runtime_error("report: Chart.js not found at " + path + " (" + how +
                             "); install Debian's libjs-chart.js or pass --chart-js FILE");
  }
  if (text.find("Chart") == std::string::npos) {
    throw std::runtime_error("report: " + path + " (" + how + ") does not look like Chart.js");
  }
  return text;
}

std::string RenderReport(const ReportPage& page, const std::string& chart_js) {
  Json data = Json::MakeObject();
  data.Set("calibration", page.calibration)
      .Set("evaluation", page.evaluation ? *page.evaluation : Json())
      .Set("pick", page.pick ? *page.pick : Json())
      .Set("comparison", page.comparison ? *page.comparison : Json())
      .Set("report", page.provenance);
  std::string html;
  html.reserve(chart_js.size() + 400000);
  html += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>tofarm calibration report</title>\n";
  html += "<style>\n";
  html += kReportCss;
  html += "</style></head>\n<body>\n";
  html += kReportBody;
  html += "\n<script>\n";
  // Chart.js's own text never holds "</script" (it would end the element); checked anyway.
  if (chart_js.find("</script") != std::string::npos) {
    throw std::runtime_error("report: the Chart.js file holds '</script' and cannot be inlined");
  }
  html += chart_js;
  html += "\n</script>\n<script id=\"report-data\" type=\"application/json\">";
  html += ScriptSafe(data.Dump());
  html += "</script>\n<script>\n";
  html += kReportJs;
  html += "\n</script>\n</body></html>\n";
  return html;
}

}  // namespace tofarm::report
