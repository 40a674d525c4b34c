#pragma once
/// The report page's own text (report_page.{html,css,js} in this folder, embedded by CMake)
/// and where Chart.js is looked for by default (TOFARM_CHART_JS at configure time).

namespace tofarm::report {

extern const char* const kReportBody;
extern const char* const kReportCss;
extern const char* const kReportJs;
extern const char* const kChartJsDefaultPath;

}  // namespace tofarm::report
