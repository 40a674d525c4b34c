// Fuzz target: the SSC-32 emulator's command parser (tofarm::control::Ssc32Emulator::Receive)
// on a simulated clock. The first byte splits the input into two writes (a command may arrive
// in pieces); the clock advances between them. Every pulse the board outputs stays in the
// board's 500-2500 µs (an offset may add ±100 µs) and the emulator never throws.
#include <algorithm>
#include <string_view>

#include "fuzz/fuzz_target.h"
#include "tofarm/control/ssc32_emulator.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  double now = 0;
  tofarm::control::Ssc32Emulator emulator([&now] { return now; });
  const std::string_view bytes = tofarm::fuzz::AsText(data + 1, size - 1);
  const std::size_t cut = std::min<std::size_t>(data[0], bytes.size());
  emulator.Receive(bytes.substr(0, cut));
  now += 0.5;
  emulator.Receive(bytes.substr(cut));
  for (now = 0.5; now < 70; now += 7) {
    for (int channel = 0; channel < 32; ++channel) {
      const auto pulse = emulator.PulseNow(channel);
      if (pulse && !(*pulse >= 400 && *pulse <= 2600)) __builtin_trap();
    }
  }
  return 0;
}
