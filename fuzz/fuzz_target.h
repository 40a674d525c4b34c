#pragma once
/// What every fuzz target in fuzz/ shares: the libFuzzer entry point's signature and the
/// rule for exceptions. A parser may refuse its input only with std::invalid_argument or
/// std::runtime_error (the two that tofarm's CLI turns into "bad input", exit 1); anything
/// else that escapes (std::bad_alloc, std::out_of_range, a yaml-cpp exception) is a bug and
/// must reach libFuzzer as a crash, so targets catch exactly these two.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace tofarm::fuzz {

/// The fuzzer's bytes as text.
inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Runs `parse`; a refusal by std::invalid_argument or std::runtime_error is a valid outcome,
/// and its message must be short enough for one terminal line: a message over 4096 bytes (the
/// input quoted whole, say) is a bug. Other exceptions propagate.
template <typename F>
void ExpectParsedOrRefused(F&& parse) {
  try {
    parse();
  } catch (const std::invalid_argument& e) {
    if (std::string_view(e.what()).size() > 4096) __builtin_trap();
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()).size() > 4096) __builtin_trap();
  }
}

}  // namespace tofarm::fuzz
