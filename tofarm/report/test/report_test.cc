// The report's inputs are read strictly and the page is self-contained.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "tofarm/arm/arm_model.h"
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
                         "provenance", "report-status", "report-data"}) {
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
  for (const Gate& g : gates) {
    if (!g.pass) {
      ++failed;
      EXPECT_EQ(g.name, "validation RMS");
      EXPECT_EQ(g.bar, 3.0);
    }
  }
  EXPECT_EQ(failed, 1);
}

TEST(ReportTest, PngDataUriIsBase64) {
  EXPECT_EQ(PngDataUri("abc"), "data:image/png;base64,YWJj");
  EXPECT_EQ(PngDataUri("ab"), "data:image/png;base64,YWI=");
  EXPECT_EQ(PngDataUri("a"), "data:image/png;base64,YQ==");
}

}  // namespace
}  // namespace tofarm::report
