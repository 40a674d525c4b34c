// Fuzz target: a calibration file (tofarm::calib::CalibrationFromYaml); what it accepts must
// survive a write and a second read.
#include <string>

#include "fuzz/fuzz_target.h"
#include "tofarm/calib/calibration_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto calibration = tofarm::calib::CalibrationFromYaml(
        std::string(tofarm::fuzz::AsText(data, size)), "fuzz calibration");
    // A calibration that was read is written and read back without a refusal.
    try {
      tofarm::calib::CalibrationFromYaml(tofarm::calib::CalibrationToYaml(calibration),
                                         "fuzz calibration written back");
    } catch (const std::exception&) {
      __builtin_trap();
    }
  });
  return 0;
}
