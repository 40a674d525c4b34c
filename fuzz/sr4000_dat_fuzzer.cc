// Fuzz target: an SR4000 SwissRangerViewer .dat frame (tofarm::tof::ParseSr4000Text). A
// frame it accepts holds no infinite coordinate on a valid pixel.
#include <cmath>

#include "fuzz/fuzz_target.h"
#include "tofarm/tof/sr4000_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto frame = tofarm::tof::ParseSr4000Text(tofarm::fuzz::AsText(data, size), "fuzz.dat");
    for (int i = 0; i < frame.pixel_count(); ++i) {
      if (frame.valid(i) && !std::isfinite(frame.distance[i])) __builtin_trap();
    }
  });
  return 0;
}
