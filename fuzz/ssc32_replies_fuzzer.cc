// Fuzz target: the SSC-32 driver's reply handling (tofarm::control::Ssc32Controller) against
// a board that answers whatever bytes the fuzzer gives, one per read, then falls silent. The
// driver asks VER, QP, moves and polls Q; it must answer with a value, nullopt or a
// std::runtime_error, and never report a pulse width the board cannot send.
#include <optional>
#include <string>
#include <string_view>

#include "fuzz/fuzz_target.h"
#include "tofarm/control/ssc32_controller.h"

namespace {

class ScriptedBoard final : public tofarm::control::ByteStream {
 public:
  explicit ScriptedBoard(std::string_view replies) : replies_(replies) {}
  void Write(std::string_view bytes) override { written_ += bytes.size(); }
  std::optional<char> ReadByte(double /*timeout_s*/) override {
    if (replies_.empty()) return std::nullopt;
    const char c = replies_.front();
    replies_.remove_prefix(1);
    return c;
  }
  // A real board's input buffer: the driver's discard drops at most what has "arrived", here
  // one byte, so most scripted bytes are still read as replies.
  void DiscardInput() override {
    if (!replies_.empty() && replies_.front() == '\0') replies_.remove_prefix(1);
  }
  std::string name() const override { return "fuzz board"; }

 private:
  std::string_view replies_;
  std::size_t written_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ScriptedBoard board(tofarm::fuzz::AsText(data, size));
  tofarm::control::Ssc32Options options;
  options.reply_timeout_s = 1e-6;
  options.late_reply_limit_s = 1e-6;
  options.poll_interval_s = 0;
  tofarm::control::Ssc32Controller controller(board, options);
  tofarm::fuzz::ExpectParsedOrRefused([&] {
    const auto version = controller.Version();
    if (version && version->size() > 257) __builtin_trap();
    for (int channel = 0; channel < 3; ++channel) {
      const auto pulse = controller.QueryPulse(channel);
      if (pulse && *pulse != 0 && !(*pulse >= 500 && *pulse <= 2500)) __builtin_trap();
    }
    controller.Move({{0, 1500}, {1, 1600}}, 0.5);
    controller.WaitUntilDone(1e-6);
    controller.Move({{0, 1400}}, 0.2);
    controller.WaitUntilDone(1e-6);
  });
  return 0;
}
