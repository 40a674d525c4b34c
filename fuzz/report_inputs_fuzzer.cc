// Fuzz target: the inputs of `tofarm report` (tofarm::report::ParseCalibrationResults,
// ParseEvaluation, ParsePickResults); what one accepts is rendered into the page, and its
// re-emitted JSON is accepted again.
#include <string>

#include "fuzz/fuzz_target.h"
#include "tofarm/report/html_report.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(tofarm::fuzz::AsText(data, size));
  using tofarm::common::Json;
  using Parser = Json (*)(const std::string&, const std::string&);
  for (const Parser parse : {static_cast<Parser>(tofarm::report::ParseCalibrationResults),
                             static_cast<Parser>(tofarm::report::ParseEvaluation),
                             static_cast<Parser>(tofarm::report::ParsePickResults)}) {
    tofarm::fuzz::ExpectParsedOrRefused([&] {
      const Json parsed = parse(text, "fuzz report input");
      // What was accepted reads back the same way, and the page is made from it.
      try {
        parse(parsed.Dump(1), "fuzz report input written back");
        if (parse == static_cast<Parser>(tofarm::report::ParseCalibrationResults)) {
          tofarm::report::ReportPage page;
          page.calibration = parsed;
          page.provenance = Json::MakeObject();
          if (tofarm::report::RenderReport(page, "").find("</script>\n</body>") == std::string::npos) __builtin_trap();
        }
      } catch (const std::exception&) {
        __builtin_trap();
      }
    });
  }
  return 0;
}
