// tofarm report: one self-contained HTML page from a calibration's results (calibrate
// --results), optionally evaluate --json's output and a pick's results (docs/formats.md).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "apps/tofarm/command_line.h"
#include "apps/tofarm/commands.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/version.h"
#include "tofarm/report/html_report.h"

namespace tofarm::apps {
namespace {

struct ReportFlags {
  std::string calibration;
  std::string evaluation;
  std::string pick;
  std::string out = "report.html";
  std::string chart_js;
  bool quiet = false;
};

void Run(const ReportFlags& flags, int& exit_code) {
  // Everything is read and the page made before the file is written (atomically).
  const std::string chart_js = report::LoadChartJs(flags.chart_js);
  report::ReportPage page;
  page.calibration = report::ReadCalibrationResults(flags.calibration);
  if (!flags.evaluation.empty()) page.evaluation = report::ReadEvaluation(flags.evaluation);
  if (!flags.pick.empty()) page.pick = report::ReadPickResults(flags.pick);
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
      "with its targets, validation and (with --evaluation) the TCP error, (with --pick) the pick's mask");
  sub->add_option("--calibration", flags->calibration,
                  "The calibration run's results (tofarm calibrate --results FILE)")
      ->required();
  sub->add_option("--evaluation", flags->evaluation,
                  "The simulator's truth comparison (tofarm evaluate --json > FILE)");
  sub->add_option("--pick", flags->pick, "A pick's results (tofarm pick --results FILE)");
  sub->add_option("--out", flags->out, "HTML file to write (atomically)")->capture_default_str();
  sub->add_option("--chart-js", flags->chart_js,
                  "Chart.js file to inline (default: $TOFARM_CHART_JS, else Debian's libjs-chart.js)");
  sub->add_flag("--quiet", flags->quiet, "Do not print where the report went");
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
