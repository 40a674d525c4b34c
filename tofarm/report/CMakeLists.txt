# tofarm::report: the results files the commands write for `tofarm report`, and the report's
# self-contained HTML page (Chart.js from Debian's libjs-chart.js, inlined at run time).
set(TOFARM_CHART_JS "/usr/share/javascript/chart.js/chart.min.js" CACHE FILEPATH
    "Chart.js file `tofarm report` inlines by default (Debian: libjs-chart.js); TOFARM_CHART_JS or --chart-js override it at run time")
file(READ report_page.html REPORT_BODY)
file(READ report_page.css REPORT_CSS)
file(READ report_page.js REPORT_JS)
configure_file(report_assets.cc.in ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS report_page.html report_page.css report_page.js)

add_library(tofarm_report results.cc html_report.cc comparison.cc ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cc)
add_library(tofarm::report ALIAS tofarm_report)
target_link_libraries(tofarm_report PUBLIC tofarm::calib tofarm::objects tofarm::targets tofarm::tof tofarm::common)

tofarm_add_test(tofarm_report report_test)
