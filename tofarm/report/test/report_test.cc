// The report's inputs are read strictly and the page is self-contained.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/units.h"
#include "tofarm/common/yaml.h"
#include "tofarm/report/comparison.h"
#include "tofarm/report/html_report.h"
#include "tofarm/report/results.h"
#include "tofarm/tof/frame.h"

namespace tofarm::report {
namespace {

using common::Json;

// A results file of a run whose estimation got nowhere: every list empty, no capture.
std::string EmptyRunResults() {
  calib::CalibrationRun run;
  run.estimate.refusals.push_back("the base rotation saw nothing");
  const Provenance p{"0.0", "2026-12-16T00:00:00Z", "test", "tofarm calibrate --results r.json"};
  return CalibrationResultsJson(run, calib::EstimatorConfig{}, arm::Al5dPreset(), p, Json()).Dump(1);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseCalibrationResults(text, "r.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ReportTest, ResultsRoundTripAndThePageHoldsEverySection) {
  const Json parsed = ParseCalibrationResults(EmptyRunResults(), "r.json");
  ReportPage page;
  page.calibration = parsed;
  page.provenance = Json::MakeObject().Set("tofarm_version", "0.0").Set("created", "now").Set("command_line", "x");
  const std::string html = RenderReport(page, "/* Chart stand-in */");
  for (const char* id : {"verdict", "parameters", "gates", "sweeps", "space", "capture", "pick", "validation",
                         "comparison", "provenance", "report-status", "report-data"}) {
    EXPECT_NE(html.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
  }
  // Nothing is fetched: no external script, stylesheet or image.
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
}

TEST(ReportTest, AStringThatWouldEndTheScriptIsEscaped) {
  const std::string text = Replace(EmptyRunResults(), "\"source\": \"test\"", "\"source\": \"</script><b>\"");
  ReportPage page;
  page.calibration = ParseCalibrationResults(text, "r.json");
  page.provenance = Json::MakeObject().Set("tofarm_version", "0").Set("created", "0").Set("command_line", "0");
  const std::string html = RenderReport(page, "");
  EXPECT_EQ(html.find("</script><b>"), std::string::npos);
}

TEST(ReportTest, BadInputIsNamedOnOneLine) {
  const std::string good = EmptyRunResults();
  EXPECT_EQ(ErrorOf(good), "");
  EXPECT_EQ(ErrorOf(Replace(good, "\"accepted\"", "\"acepted\"")), "r.json: unknown key 'acepted'");
  EXPECT_EQ(ErrorOf(Replace(good, "tofarm-calibration-results/1", "tofarm-calibration-results/9")),
            "r.json: format: is 'tofarm-calibration-results/9', expected 'tofarm-calibration-results/1'");
  EXPECT_EQ(ErrorOf(Replace(good, "\"validation_rms_mm\": 0", "\"validation_rms_mm\": \"0\"")),
            "r.json: validation_rms_mm: expected a number");
  EXPECT_EQ(ErrorOf(Replace(good, "\"accepted\": false,", "")), "r.json: accepted: missing");
  EXPECT_NE(ErrorOf("format: tofarm-calibration/1\nX_CB: {}\n").find("is a calibration file"), std::string::npos);
  EXPECT_NE(ErrorOf("{\"format\": ").find("r.json"), std::string::npos);
  EXPECT_THROW(ParseEvaluation("{\"poses\": 1}", "e.json"), std::invalid_argument);
  EXPECT_THROW(LoadChartJs("/nonexistent/chart.js"), std::runtime_error);
}

TEST(ReportTest, GatesFollowTheEstimatorsBars) {
  calib::EstimateResult r;
  r.calibration.validation_rms_mm = 3.5;
  r.calibration.validation_max_mm = 1;
  r.calibration.validation_poses = 8;
  r.calibration.refinement.converged = true;
  const auto gates = QualityGates(r, calib::EstimatorConfig{}, arm::Al5dPreset());
  int failed = 0;
  for (const calib::QualityGate& g : gates) {
    if (!g.pass) {
      ++failed;
      EXPECT_EQ(g.name, "validation RMS");
      EXPECT_EQ(g.bar, 3.0);
    }
  }
  EXPECT_EQ(failed, 1);
}

// A results file of an accepted run: X_CB, the maps and the source given.
std::string RunResults(const common::RigidTransform& X_CB, const std::string& source, double wrist_gain_deg_per_us,
                       double wrist_offset_deg) {
  calib::CalibrationRun run;
  calib::Calibration& c = run.estimate.calibration;
  c.arm = arm::Al5dPreset();
  c.X_CB = X_CB;
  c.source = source;
  c.arm.servos[static_cast<int>(arm::Joint::kWrist)].gain_deg_per_us = wrist_gain_deg_per_us;
  c.arm.servos[static_cast<int>(arm::Joint::kWrist)].offset_deg = wrist_offset_deg;
  run.estimate.accepted = true;
  const Provenance p{"0.0", "2026-12-24T00:00:00Z", source, "tofarm calibrate --results r.json"};
  return CalibrationResultsJson(run, calib::EstimatorConfig{}, arm::Al5dPreset(), p, Json()).Dump(1);
}

std::string Evaluation(double tcp_rms_mm) {
  return "{\"poses\": 100, \"tcp_rms_mm\": " + std::to_string(tcp_rms_mm) +
         ", \"tcp_max_mm\": 9, \"tcp_errors_mm\": [], \"servos\": [], \"base_point_error_mm\": 0.5, "
         "\"base_axis_error_deg\": 0.25}";
}

TEST(ReportTest, ResultsHoldTheMethodAndTheRotation) {
  common::RigidTransform X_CB = common::RigidTransform::Identity();
  X_CB.linear() = Eigen::AngleAxisd(0.3, common::Vector3(0, 1, 1).normalized()).toRotationMatrix();
  X_CB.translation() = common::Vector3(0.01, -0.2, 0.9);
  const CalibrationSummary discs = SummarizeCalibrationResults(RunResults(X_CB, "simulator, seed 1", 0.09, 1), "d.json");
  EXPECT_EQ(discs.method, "discs");
  ASSERT_TRUE(discs.R_CB.has_value());
  EXPECT_LT((*discs.R_CB - X_CB.rotation()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(discs.p_CB_mm.y(), -200, 1e-9);
  EXPECT_TRUE(discs.accepted);
  const CalibrationSummary markerless =
      SummarizeCalibrationResults(RunResults(X_CB, "markerless shape fit, simulator, seed 1", 0.09, 1), "m.json");
  EXPECT_EQ(markerless.method, "markerless");
}

TEST(ReportTest, CompareGivesTheDifferencesBMinusA) {
  common::RigidTransform X_a = common::RigidTransform::Identity();
  X_a.linear() = Eigen::AngleAxisd(0.7, common::Vector3(1, 0, 0)).toRotationMatrix();
  X_a.translation() = common::Vector3(0.1, 0.05, 0.8);
  common::RigidTransform X_b = X_a;
  // B turned 1.5° about an axis of its own and moved (3, −4, 0) mm in C.
  X_b.linear() = X_a.linear() * Eigen::AngleAxisd(common::DegToRad(1.5), common::Vector3(0, 0.6, 0.8)).toRotationMatrix();
  X_b.translation() += common::Vector3(0.003, -0.004, 0);
  CalibrationSummary a = SummarizeCalibrationResults(RunResults(X_a, "simulator", 0.1, 2.0), "discs.json");
  CalibrationSummary b = SummarizeCalibrationResults(RunResults(X_b, "markerless shape fit", 0.101, 1.25), "ml.json");
  const std::string without_truth = CompareCalibrations(a, b).Dump();
  EXPECT_NE(without_truth.find("\"tcp_rms_difference_mm\":null"), std::string::npos) << without_truth;
  a.truth = SummarizeEvaluation(Evaluation(0.25), "ea.json");
  b.truth = SummarizeEvaluation(Evaluation(2.5), "eb.json");
  // Read back as the page does.
  const common::YamlNode c = common::YamlNode::LoadString(CompareCalibrations(a, b).Dump(), "comparison");
  const common::YamlNode x = c.Map("X_CB");
  EXPECT_NEAR(x.RequiredNumber("translation_distance_mm"), 5.0, 1e-9);
  EXPECT_NEAR(x.RequiredVector("translation_difference_mm").y(), -4.0, 1e-9);
  EXPECT_NEAR(x.RequiredNumber("rotation_difference_deg"), 1.5, 1e-9);
  EXPECT_NEAR(c.RequiredNumber("tcp_rms_difference_mm"), 2.25, 1e-9);
  EXPECT_EQ(c.Map("a").RequiredString("method"), "discs");
  EXPECT_EQ(c.Map("b").RequiredString("method"), "markerless");
  EXPECT_NEAR(c.Map("b").Map("truth").RequiredNumber("tcp_rms_mm"), 2.5, 1e-9);
  const std::vector<common::YamlNode> servos = c.List("servos");
  ASSERT_EQ(servos.size(), 4u);
  const common::YamlNode& wrist = servos[static_cast<int>(arm::Joint::kWrist)];
  EXPECT_EQ(wrist.RequiredString("joint"), "wrist");
  EXPECT_NEAR(wrist.RequiredNumber("gain_difference_percent"), 1.0, 1e-9);
  EXPECT_NEAR(wrist.RequiredNumber("gain_difference_deg_per_us"), 0.001, 1e-12);
  EXPECT_NEAR(wrist.RequiredNumber("offset_difference_deg"), -0.75, 1e-12);
  EXPECT_NEAR(servos[0].RequiredNumber("offset_difference_deg"), 0, 1e-12);

  // The page carries it.
  ReportPage page;
  page.calibration = ParseCalibrationResults(RunResults(X_a, "simulator", 0.1, 2.0), "discs.json");
  page.comparison = CompareCalibrations(a, b);
  page.provenance = Json::MakeObject().Set("tofarm_version", "0").Set("created", "0").Set("command_line", "0");
  const std::string html = RenderReport(page, "");
  EXPECT_NE(html.find("id=\"comparison\""), std::string::npos);
  EXPECT_NE(html.find("\"comparison\":{\"a\":"), std::string::npos);
}

TEST(ReportTest, CompareReadsStrictlyAndOlderFilesLackOnlyTheRotation) {
  const std::string good = RunResults(common::RigidTransform::Identity(), "markerless shape fit", 0.1, 0);
  auto error_of = [](const std::string& text) {
    try {
      SummarizeCalibrationResults(text, "m.json");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of(Replace(good, "\"method\": \"markerless\"", "\"method\": \"shape\"")),
            "m.json: method: is 'shape', expected 'discs' or 'markerless'");
  EXPECT_EQ(error_of(Replace(good, "\"accepted\"", "\"acepted\"")), "m.json: unknown key 'acepted'");
  common::RigidTransform stretched = common::RigidTransform::Identity();
  stretched.linear() *= 1.001;
  EXPECT_EQ(error_of(RunResults(stretched, "simulator", 0.1, 0)),
            "m.json: R_CB: not a rotation (orthonormal rows, determinant +1, within 1e-6)");
  EXPECT_THROW(SummarizeEvaluation("{\"poses\": 1}", "e.json"), std::invalid_argument);
  // A file written before `method` and `R_CB`: the method from its source, no rotation.
  std::string old = Replace(good, "\"method\": \"markerless\",", "");
  const auto at = old.find("\"R_CB\"");
  ASSERT_NE(at, std::string::npos);
  old.erase(at, old.find("\"base_point_sigma_mm\"", at) - at);  // the key, its value and its comma
  const CalibrationSummary s = SummarizeCalibrationResults(old, "old.json");
  EXPECT_EQ(s.method, "markerless");
  EXPECT_FALSE(s.R_CB.has_value());
  const std::string compared = CompareCalibrations(s, SummarizeCalibrationResults(good, "m.json")).Dump();
  EXPECT_NE(compared.find("\"rotation_difference_deg\":null"), std::string::npos) << compared;
  // Not the same arm's joints.
  CalibrationSummary other = s;
  other.servos.pop_back();
  EXPECT_THROW(CompareCalibrations(s, other), std::invalid_argument);
  other = s;
  other.servos[1].joint = "elbow";
  EXPECT_THROW(CompareCalibrations(s, other), std::invalid_argument);
}

TEST(ReportTest, PngDataUriIsBase64) {
  EXPECT_EQ(PngDataUri("abc"), "data:image/png;base64,YWJj");
  EXPECT_EQ(PngDataUri("ab"), "data:image/png;base64,YWI=");
  EXPECT_EQ(PngDataUri("a"), "data:image/png;base64,YQ==");
}

}  // namespace
}  // namespace tofarm::report
