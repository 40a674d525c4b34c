// tofarm report: one self-contained HTML page from a calibration's results (calibrate
// --results), optionally evaluate --json's output and a pick's results (docs/formats.md).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "apps/tofarm/command_line.h"
#include "apps/tofarm/commands.h"
#include "tofarm/calib/session_calibration.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/version.h"
#include "tofarm/report/comparison.h"
#include "tofarm/report/html_report.h"
#include "tofarm/report/results.h"
#include "tofarm/session/capture_file.h"
#include "tofarm/session/manifest.h"

namespace tofarm::apps {
namespace {

struct ReportFlags {
  std::string calibration;
  std::string evaluation;
  std::string pick;
  std::string compare;
  std::string compare_evaluation;
  std::string session;
  int capture = 0;
  std::string out = "report.html";
  std::string chart_js;
  bool quiet = false;
};

// --session DIR: the capture the page shows, from a recorded session (calibrate --record DIR):
// capture `number`, or by default the base rotation's middle pose (as calibrate --results).
common::Json SessionCapture(const std::string& dir, int number) {
  const session::Manifest m = session::ReadManifest(dir);
  if (m.captures.empty()) throw std::invalid_argument("--session " + dir + ": the session holds no capture");
  if (number == 0) {
    number = report::DefaultCaptureNumber();
    if (number > static_cast<int>(m.captures.size())) number = static_cast<int>(m.captures.size());
  }
  if (number < 1 || number > static_cast<int>(m.captures.size())) {
    throw std::invalid_argument("--capture " + std::to_string(number) + ": the session " + dir + " holds captures 1 to " +
                                std::to_string(m.captures.size()));
  }
  const session::RecordedCapture& c = m.captures[static_cast<std::size_t>(number - 1)];
  const tof::Frame frame =
      session::ReadCaptureImages(std::filesystem::path(dir) / c.folder, c.images, c.width, c.height);
  const tof::CameraModel camera(m.camera);
  const arm::ArmModel nominal = calib::SessionNominalArm(dir, m);
  return report::CalibrationCaptureJson(frame, camera, nominal, number, "capture " + std::to_string(number) + " of " + dir);
}

void Run(const ReportFlags& flags, int& exit_code) {
  // Everything is read and the page made before the file is written (atomically).
  const std::string chart_js = report::LoadChartJs(flags.chart_js);
  report::ReportPage page;
  // Each file read once; the comparison's summaries come from the same texts.
  const std::string calibration_text = common::ReadFile(flags.calibration);
  page.calibration = report::ParseCalibrationResults(calibration_text, flags.calibration);
  std::string evaluation_text;
  if (!flags.evaluation.empty()) {
    evaluation_text = common::ReadFile(flags.evaluation);
    page.evaluation = report::ParseEvaluation(evaluation_text, flags.evaluation);
  }
  if (!flags.pick.empty()) page.pick = report::ReadPickResults(flags.pick);
  if (!flags.compare.empty()) {
    report::CalibrationSummary a = report::SummarizeCalibrationResults(calibration_text, flags.calibration);
    report::CalibrationSummary b = report::SummarizeCalibrationResults(common::ReadFile(flags.compare), flags.compare);
    if (!flags.evaluation.empty()) a.truth = report::SummarizeEvaluation(evaluation_text, flags.evaluation);
    if (!flags.compare_evaluation.empty()) {
      b.truth = report::SummarizeEvaluation(common::ReadFile(flags.compare_evaluation), flags.compare_evaluation);
    }
    page.comparison = report::CompareCalibrations(a, b);
  }
  if (!flags.session.empty()) page.calibration.Set("capture", SessionCapture(flags.session, flags.capture));
  page.provenance = common::Json::MakeObject()
                        .Set("tofarm_version", common::kVersion)
                        .Set("created", common::NowIso8601())
                        .Set("command_line", CommandLine());
  common::WriteFileAtomically(flags.out, report::RenderReport(page, chart_js));
  if (!flags.quiet) std::printf("report written to %s\n", flags.out.c_str());
  exit_code = kExitOk;
}

}  // namespace

void AddReportCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<ReportFlags>();
  CLI::App* sub = app.add_subcommand(
      "report",
      "Write one self-contained HTML page (opens offline) that shows a calibration's quality: verdict, "
      "parameters with 1 sigma, every gate, the sweeps' lines and residuals, the targets in 3D, a capture "
      "with its targets, validation and (with --evaluation) the TCP error, (with --pick) the pick's mask, "
      "(with --compare) a second calibration beside the first");
  sub->add_option("--calibration", flags->calibration,
                  "The calibration run's results (tofarm calibrate --results FILE)")
      ->required();
  sub->add_option("--evaluation", flags->evaluation,
                  "The simulator's truth comparison (tofarm evaluate --json > FILE)");
  sub->add_option("--pick", flags->pick, "A pick's results (tofarm pick --results FILE)");
  CLI::Option* compare = sub->add_option(
      "--compare", flags->compare,
      "A second calibration of the same arm (tofarm calibrate [--markerless] --results FILE): the page "
      "compares it with --calibration's (X_CB, every servo's map, gates, validation)");
  sub->add_option("--compare-evaluation", flags->compare_evaluation,
                  "The simulator's truth comparison of --compare's calibration (tofarm evaluate --json > FILE)")
      ->needs(compare);
  CLI::Option* session = sub->add_option(
      "--session", flags->session,
      "A recorded calibration session (calibrate --record DIR): the capture shown comes from it");
  sub->add_option("--capture", flags->capture,
                  "With --session: which capture (1 = the first); default the base rotation's middle pose")
      ->check(CLI::Range(1, 1000000))
      ->needs(session);
  sub->add_option("--out", flags->out, "HTML file to write (atomically)")->capture_default_str();
  sub->add_option("--chart-js", flags->chart_js,
                  "Chart.js file to inline (default: $TOFARM_CHART_JS, else Debian's libjs-chart.js)");
  sub->add_flag("--quiet", flags->quiet, "Do not print where the report went");
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
