#include "tofarm/control/ssc32_protocol.h"

#include <cmath>
#include <stdexcept>

namespace tofarm::control::ssc32 {

std::string FormatGroupMove(const std::vector<ChannelPulse>& pulses,
                            std::optional<int> move_time_ms) {
  if (pulses.empty()) throw std::invalid_argument("SSC-32 move: no channels given");
  std::string out;
  for (const auto& p : pulses) {
    if (p.channel < 0 || p.channel > kMaxChannel) {
      throw std::invalid_argument("SSC-32 move: channel " + std::to_string(p.channel) +
                                  " is outside 0-31");
    }
    if (!std::isfinite(p.pulse_us)) {
      throw std::invalid_argument("SSC-32 move: channel " + std::to_string(p.channel) +
                                  " pulse is not a number");
    }
    const long pw = std::lround(p.pulse_us);
    if (pw < kMinPulseUs || pw > kMaxPulseUs) {
      throw std::invalid_argument("SSC-32 move: channel " + std::to_string(p.channel) +
                                  " pulse " + std::to_string(pw) + " us is outside 500-2500 us");
    }
    out += "#" + std::to_string(p.channel) + "P" + std::to_string(pw);
  }
  if (move_time_ms) {
    if (*move_time_ms < 0 || *move_time_ms > kMaxMoveTimeMs) {
      throw std::invalid_argument("SSC-32 move: time " + std::to_string(*move_time_ms) +
                                  " ms is outside 0-65535 ms");
    }
    out += "T" + std::to_string(*move_time_ms);
  }
  out += '\r';
  return out;
}

namespace {
void CheckChannel(const char* command, int channel) {
  if (channel < 0 || channel > kMaxChannel) {
    throw std::invalid_argument(std::string("SSC-32 ") + command + ": channel " +
                                std::to_string(channel) + " is outside 0-31");
  }
}
}  // namespace

std::string FormatQueryPulse(int channel) {
  CheckChannel("QP", channel);
  return "QP" + std::to_string(channel) + "\r";
}

std::string FormatStop(int channel) {
  CheckChannel("STOP", channel);
  return "STOP " + std::to_string(channel) + "\r";
}

}  // namespace tofarm::control::ssc32
