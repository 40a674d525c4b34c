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
  if (!(late_reply_limit_s > 0 && late_reply_limit_s <= 60)) {
    throw std::invalid_argument("SSC-32 options: late_reply_limit_s must be in (0, 60]");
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
  if (move_time_s > 0 && move_time_s < 0.001) {
    throw std::invalid_argument("SSC-32 move: move time " + std::to_string(move_time_s * 1000.0) +
                                " ms is under the board's 1 ms step and would be sent as T0 (full "
                                "speed); give 0 for full speed or at least 1 ms");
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
  }
  // Ask the board about every channel this controller has not commanded yet: a board that
  // kept driving it while the program restarted knows where the servo is and honours T.
  std::set<int> driven;
  for (const auto& p : pulses) {
    if (commanded_.count(p.channel)) continue;
    const auto pw = QueryPulse(p.channel);
    if (!pw) {
      throw std::runtime_error("SSC-32 move: cannot tell whether the board drives channel " +
                               std::to_string(p.channel) + " (" + last_error_ +
                               "); no move was sent");
    }
    if (*pw > 0) driven.insert(p.channel);
  }
  for (const auto& p : pulses) {
    (commanded_.count(p.channel) || driven.count(p.channel) ? others : first).push_back(p);
  }
  // Format everything before sending anything, so a bad value sends nothing.
  std::string bytes;
  if (!first.empty()) bytes += ssc32::FormatGroupMove(first, std::nullopt);
  if (!others.empty()) {
    bytes += ssc32::FormatGroupMove(others, static_cast<int>(std::lround(move_time_s * 1000.0)));
  }
  if (bytes.empty()) return;
  link_.Write(bytes);
  for (const auto& p : pulses) commanded_.insert(p.channel);
}

void Ssc32Controller::Stop(const std::vector<int>& channels) {
  std::string bytes;
  for (const int c : channels) bytes += ssc32::FormatStop(c);
  if (!bytes.empty()) link_.Write(bytes);
}

bool Ssc32Controller::WaitUntilDone(double timeout_s) {
  const double deadline = Now() + timeout_s;
  for (;;) {
    SendQuery(ssc32::FormatQueryMovement());
    const auto reply = ReadReply(Owed::kByte);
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
      lost_sync_ = true;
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
  SendQuery(ssc32::FormatVersion());
  std::string out;
  for (;;) {
    const auto c = ReadReply(Owed::kLine);
    if (!c) {
      if (out.empty()) {
        last_error_ = link_.name() + ": no reply to VER";
        return std::nullopt;
      }
      break;  // a reply without its CR: take what came
    }
    if (*c == '\r') break;
    out += *c;
    if (out.size() > 256) {
      lost_sync_ = true;
      break;
    }
  }
  last_error_.clear();
  return out;
}

std::optional<double> Ssc32Controller::QueryPulse(int channel) {
  SendQuery(ssc32::FormatQueryPulse(channel));
  const auto c = ReadReply(Owed::kByte);
  if (!c) {
    last_error_ = link_.name() + ": no reply to QP" + std::to_string(channel) + " within " +
                  std::to_string(static_cast<int>(options_.reply_timeout_s * 1000)) + " ms";
    return std::nullopt;
  }
  const int pw = ssc32::DecodeQueryPulse(static_cast<unsigned char>(*c));
  // The board outputs 500-2500 us, or nothing (0).
  if (pw != 0 && (pw < ssc32::kMinPulseUs || pw > ssc32::kMaxPulseUs)) {
    lost_sync_ = true;
    last_error_ = link_.name() + ": reply to QP" + std::to_string(channel) + " (" +
                  std::to_string(pw) + " us) is not a pulse width the board can send";
    return std::nullopt;
  }
  last_error_.clear();
  return static_cast<double>(pw);
}

void Ssc32Controller::SendQuery(const std::string& command) {
  Resync();
  link_.DiscardInput();  // nothing is owed now: whatever is waiting was never asked for
  link_.Write(command);
}

std::optional<char> Ssc32Controller::ReadReply(Owed kind) {
  const auto c = link_.ReadByte(options_.reply_timeout_s);
  if (!c) owed_.push_back(kind);  // it may still come: the next query first reads it
  return c;
}

void Ssc32Controller::Resync() {
  // The board answers in order, so the replies still owed come before any new one: read them
  // (the rest of a line up to its CR, or one byte each) before asking anything else.
  const double deadline = Now() + options_.late_reply_limit_s;
  while (!owed_.empty() && !lost_sync_) {
    const double left = deadline - Now();
    if (left <= 0) break;  // never sent (a board reset, or unpowered): nothing more is coming
    const auto c = link_.ReadByte(left);
    if (!c) continue;
    if (owed_.front() == Owed::kByte || *c == '\r') owed_.pop_front();
  }
  if (lost_sync_) {
    // How many bytes are still coming is unknown: wait until the line has been quiet for
    // late_reply_limit_s. A board replies within 5 ms (User Guide p. 33).
    for (int dropped = 0; link_.ReadByte(options_.late_reply_limit_s); ++dropped) {
      if (dropped >= 4096) throw std::runtime_error(link_.name() + ": the board keeps sending unasked bytes");
    }
  }
  owed_.clear();
  lost_sync_ = false;
}

}  // namespace tofarm::control
