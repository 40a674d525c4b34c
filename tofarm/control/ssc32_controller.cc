#include "tofarm/control/ssc32_controller.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "tofarm/control/ssc32_protocol.h"

namespace tofarm::control {

void Ssc32Options::Validate() const {
  for (const auto& [ch, lim] : channel_limits_us) {
    if (ch < 0 || ch > ssc32::kMaxChannel) {
      throw std::invalid_argument("SSC-32 options: channel " + std::to_string(ch) +
                                  " is outside 0-31");
    }
    if (!(lim.first >= ssc32::kMinPulseUs && lim.second <= ssc32::kMaxPulseUs &&
          lim.first < lim.second)) {
      throw std::invalid_argument("SSC-32 options: channel " + std::to_string(ch) +
                                  " limits must satisfy 500 <= min < max <= 2500 us");
    }
  }
  if (!(reply_timeout_s > 0 && reply_timeout_s <= 10)) {
    throw std::invalid_argument("SSC-32 options: reply_timeout_s must be in (0, 10]");
  }
  if (!(poll_interval_s >= 0 && poll_interval_s <= 1)) {
    throw std::invalid_argument("SSC-32 options: poll_interval_s must be in [0, 1]");
  }
}

Ssc32Controller::Ssc32Controller(ByteStream& link, Ssc32Options options)
    : link_(link), options_(std::move(options)) {
  options_.Validate();
}

void Ssc32Controller::Move(const std::vector<ChannelPulse>& pulses, double move_time_s) {
  if (!(move_time_s >= 0 && move_time_s <= ssc32::kMaxMoveTimeMs / 1000.0)) {
    throw std::invalid_argument("SSC-32 move: move time " + std::to_string(move_time_s) +
                                " s is outside 0-65.535 s");
  }
  std::vector<ChannelPulse> first, others;
  std::set<int> seen;
  for (const auto& p : pulses) {
    if (!seen.insert(p.channel).second) {
      throw std::invalid_argument("SSC-32 move: channel " + std::to_string(p.channel) +
                                  " is given twice");
    }
    double lo = ssc32::kMinPulseUs, hi = ssc32::kMaxPulseUs;
    if (auto it = options_.channel_limits_us.find(p.channel); it != options_.channel_limits_us.end()) {
      lo = it->second.first;
      hi = it->second.second;
    }
    if (!(p.pulse_us >= lo && p.pulse_us <= hi)) {
      throw std::invalid_argument("SSC-32 move: channel " + std::to_string(p.channel) + " pulse " +
                                  std::to_string(p.pulse_us) + " us is outside its limits [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "] us");
    }
    (commanded_.count(p.channel) ? others : first).push_back(p);
  }
  // Format everything before sending anything, so a bad value sends nothing.
  std::string bytes;
  if (!first.empty()) bytes += ssc32::FormatGroupMove(first, std::nullopt);
  if (!others.empty()) {
    bytes += ssc32::FormatGroupMove(others, static_cast<int>(std::lround(move_time_s * 1000.0)));
  }
  if (bytes.empty()) return;
  link_.Write(bytes);
  for (const auto& p : first) commanded_.insert(p.channel);
}

void Ssc32Controller::Stop(const std::vector<int>& channels) {
  std::string bytes;
  for (const int c : channels) bytes += ssc32::FormatStop(c);
  if (!bytes.empty()) link_.Write(bytes);
}

bool Ssc32Controller::WaitUntilDone(double timeout_s) {
  const double deadline = Now() + timeout_s;
  for (;;) {
    link_.DiscardInput();
    link_.Write(ssc32::FormatQueryMovement());
    const auto reply = link_.ReadByte(options_.reply_timeout_s);
    if (!reply) {
      last_error_ = link_.name() + ": no reply to Q within " +
                    std::to_string(static_cast<int>(options_.reply_timeout_s * 1000)) +
                    " ms (check the cable, the power and the baud rate)";
    } else if (*reply == '.') {
      last_error_.clear();
      return true;
    } else if (*reply == '+') {
      last_error_ = link_.name() + ": move still running after " +
                    std::to_string(timeout_s) + " s";
    } else {
      last_error_ = link_.name() + ": unexpected reply to Q (byte " +
                    std::to_string(static_cast<unsigned char>(*reply)) + ")";
    }
    if (Now() >= deadline) return false;
    Sleep(options_.poll_interval_s);
  }
}

void Ssc32Controller::Sleep(double duration_s) {
  if (duration_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(duration_s));
}

double Ssc32Controller::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::optional<std::string> Ssc32Controller::Version() {
  link_.DiscardInput();
  link_.Write(ssc32::FormatVersion());
  std::string out;
  for (;;) {
    const auto c = link_.ReadByte(options_.reply_timeout_s);
    if (!c) {
      if (out.empty()) {
        last_error_ = link_.name() + ": no reply to VER";
        return std::nullopt;
      }
      break;  // a reply without its CR: take what came
    }
    if (*c == '\r') break;
    out += *c;
    if (out.size() > 256) break;
  }
  last_error_.clear();
  return out;
}

std::optional<double> Ssc32Controller::QueryPulse(int channel) {
  const std::string cmd = ssc32::FormatQueryPulse(channel);
  link_.DiscardInput();
  link_.Write(cmd);
  const auto c = link_.ReadByte(options_.reply_timeout_s);
  if (!c) {
    last_error_ = link_.name() + ": no reply to QP" + std::to_string(channel);
    return std::nullopt;
  }
  last_error_.clear();
  return static_cast<double>(ssc32::DecodeQueryPulse(static_cast<unsigned char>(*c)));
}

}  // namespace tofarm::control
