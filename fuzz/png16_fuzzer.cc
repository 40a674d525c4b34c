// Fuzz target: the 16-bit greyscale PNG reader (tofarm::tof::DecodeGray16Png) and its tEXt
// reader. A decoded image's pixel count matches its size.
#include <cstddef>

#include "fuzz/fuzz_target.h"
#include "tofarm/tof/png_image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = tofarm::fuzz::AsText(data, size);
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto image = tofarm::tof::DecodeGray16Png(bytes, "fuzz.png");
    if (image.pixels.size() !=
        static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
      __builtin_trap();
    }
  });
  tofarm::fuzz::ExpectParsedOrRefused([&] { tofarm::tof::ReadPngText(bytes, "fuzz.png"); });
  return 0;
}
