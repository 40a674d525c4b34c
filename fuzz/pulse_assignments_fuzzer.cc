// Fuzz target: the --pose / --pulse strings ("base=1500,shoulder=1400", parsed by
// tofarm::arm::ParsePulseAssignments). Every value it returns is finite.
#include <cmath>
#include <string>

#include "fuzz/fuzz_target.h"
#include "tofarm/arm/arm_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto pulses = tofarm::arm::ParsePulseAssignments(
        std::string(tofarm::fuzz::AsText(data, size)), tofarm::arm::NeutralPulses());
    for (const double us : pulses) {
      if (!std::isfinite(us)) __builtin_trap();
    }
  });
  return 0;
}
