#pragma once
/// `tofarm report`: one self-contained HTML page (docs/formats.md, "Report inputs") from a
/// calibration's results file, and optionally `evaluate --json`'s output, a pick's results
/// file and a second calibration compared with the first (comparison.h). The inputs are read strictly (a wrong format, a missing or unknown key, a value of the
/// wrong type: std::invalid_argument naming the file and the key); the page carries them as
/// JSON, Chart.js (inlined) draws the charts and the page's own script the tables, the
/// rotatable 3D view and the images.

#include <filesystem>
#include <optional>
#include <string>

#include "tofarm/common/json.h"

namespace tofarm::report {

/// The three inputs, validated and re-emitted as JSON.
common::Json ReadCalibrationResults(const std::filesystem::path& path);
common::Json ReadEvaluation(const std::filesystem::path& path);
common::Json ReadPickResults(const std::filesystem::path& path);

/// Same, from text; `name` names the document in messages.
common::Json ParseCalibrationResults(const std::string& text, const std::string& name);
common::Json ParseEvaluation(const std::string& text, const std::string& name);
common::Json ParsePickResults(const std::string& text, const std::string& name);

/// The Chart.js file: `override_path` when not empty, else $TOFARM_CHART_JS when set, else
/// the path configured at build time (Debian's libjs-chart.js). Throws std::runtime_error with
/// one line naming the path and the package when it is missing or unreadable.
std::string LoadChartJs(const std::string& override_path);

struct ReportPage {
  common::Json calibration;  ///< ReadCalibrationResults
  std::optional<common::Json> evaluation;
  std::optional<common::Json> pick;
  /// CompareCalibrations (tofarm/report/comparison.h): a second calibration beside the first.
  std::optional<common::Json> comparison;
  common::Json provenance;   ///< the report's own: tofarm_version, created, command_line
};

/// The page's HTML: no reference to anything outside it.
std::string RenderReport(const ReportPage& page, const std::string& chart_js);

}  // namespace tofarm::report
