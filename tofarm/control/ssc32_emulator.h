#pragma once
/// An emulator of the SSC-32 servo controller's serial protocol, for tests and for trying
/// the tools without hardware. It parses what the real board parses (ssc32_protocol.h),
/// keeps every channel's pulse width moving on the given clock as the board does (group
/// moves start and end together; T is a minimum time and S a per-servo speed ceiling; a
/// channel's first move ignores T and S, as the real board cannot know where the servo is),
/// and answers every query the board answers: Q, QP (0 for a channel sending no pulses),
/// VER, the digital inputs A–F (level) and AL–FL (latched), the analog inputs VA–VH, and the
/// registers (R<n>, RDFLT). It applies `#n PO` pulse offsets (±100 µs, added to the pulse the
/// channel outputs) and `#n H` / `#n L` / `#<bank>:<byte>` discrete outputs (the channel then
/// sends a level, not pulses). A query it cannot parse still gets an answer of the query's
/// kind (a QP of channel 40 gets a 0 byte), so no client waits for a reply a board would
/// have sent. `PtyEmulator` serves it on a pseudo-terminal so a real
/// SerialPort can talk to it.

#include <array>
#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "tofarm/control/byte_stream.h"

namespace tofarm::control {

class Ssc32Emulator {
 public:
  /// `clock` returns seconds (monotonic). The default uses std::chrono::steady_clock.
  explicit Ssc32Emulator(std::function<double()> clock = {});

  /// Feeds received bytes; returns the reply bytes to send back (possibly empty).
  std::string Receive(std::string_view bytes);

  /// The pulse width the board outputs on `channel` now (µs), nullopt when it is off.
  std::optional<double> PulseNow(int channel) const;
  /// True while a move is running.
  bool Moving() const;
  /// The pulse offset set by `#n PO`, µs.
  int OffsetUs(int channel) const { return offsets_us_.at(static_cast<std::size_t>(channel)); }
  /// The level a channel outputs after `#n H` / `#n L` / a byte output; nullopt while it sends
  /// pulses (or nothing).
  std::optional<bool> OutputLevel(int channel) const;
  /// Sets digital input `input` ('A'–'F') to `high`. Going low also sets its latch.
  void SetInput(char input, bool high);
  /// Sets analog input `input` ('A'–'H', read by VA–VH) to `volts` (0–5 V).
  void SetAnalog(char input, double volts);
  /// Command lines received (without CR), in order, for tests.
  const std::vector<std::string>& lines() const { return lines_; }
  /// Lines the emulator could not parse, with why.
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  struct Channel {
    bool on = false;
    double start_us = 0, target_us = 0;
    double t0 = 0, duration = 0;
  };
  std::string Execute(const std::string& line);
  std::string ExecuteQueries(const std::string& line);
  void ExecuteHashLine(const std::string& line);
  double Now() const { return clock_(); }
  double PulseAt(const Channel& c, double t) const;

  std::function<double()> clock_;
  std::array<Channel, 32> channels_{};
  std::array<int, 32> offsets_us_{};
  std::array<std::optional<bool>, 32> levels_{};
  /// The inputs' weak pull-ups make an open input read high (User Guide p. 33).
  std::array<bool, 6> input_high_{true, true, true, true, true, true};
  /// True when the input has been low since its latched value was last read.
  std::array<bool, 6> input_went_low_{};
  std::array<double, 8> analog_volts_{};
  std::array<int, 64> registers_{};
  std::string pending_;
  std::vector<std::string> lines_;
  std::vector<std::string> errors_;
};

/// An in-memory ByteStream to an Ssc32Emulator: what is written is fed to the emulator and
/// its replies are read back, with no device in between.
class EmulatorLink final : public ByteStream {
 public:
  explicit EmulatorLink(Ssc32Emulator& emulator) : emulator_(emulator) {}
  void Write(std::string_view bytes) override { replies_ += emulator_.Receive(bytes); }
  std::optional<char> ReadByte(double /*timeout_s*/) override {
    if (replies_.empty()) return std::nullopt;
    const char c = replies_.front();
    replies_.erase(replies_.begin());
    return c;
  }
  void DiscardInput() override { replies_.clear(); }
  std::string name() const override { return "SSC-32 emulator"; }

 private:
  Ssc32Emulator& emulator_;
  std::string replies_;
};

/// Runs an Ssc32Emulator on the master side of a pseudo-terminal in a background thread.
class PtyEmulator {
 public:
  /// Opens the pseudo-terminal. Throws std::runtime_error when the system has none.
  PtyEmulator();
  ~PtyEmulator();
  PtyEmulator(const PtyEmulator&) = delete;
  PtyEmulator& operator=(const PtyEmulator&) = delete;

  /// The slave device path to open with SerialPort (e.g. /dev/pts/3).
  const std::string& device() const { return device_; }
  /// Runs `f` on the emulator under its lock.
  void With(const std::function<void(Ssc32Emulator&)>& f);
  /// When true the emulator stops answering (to test the driver's timeouts).
  void SetMute(bool mute) { mute_ = mute; }
  /// Holds each reply back this long before sending it, s (to test late replies).
  void SetReplyDelay(double delay_s) { reply_delay_s_ = delay_s; }
  /// When true every reply byte is sent as 0xFF: garbage, as from a board at another baud
  /// rate (to test the driver's handling of answers a board cannot give).
  void SetGarbage(bool garbage) { garbage_ = garbage; }

 private:
  void Serve();

  int master_fd_ = -1;
  std::string device_;
  std::mutex mutex_;
  Ssc32Emulator emulator_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> mute_{false};
  std::atomic<double> reply_delay_s_{0.0};
  std::atomic<bool> garbage_{false};
  std::thread thread_;
};

}  // namespace tofarm::control
