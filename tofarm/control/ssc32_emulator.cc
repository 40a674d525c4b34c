#include "tofarm/control/ssc32_emulator.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace tofarm::control {
namespace {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Reads a decimal number at `s[i]`, advancing i; nullopt when there is none.
std::optional<long> ReadNumber(const std::string& s, std::size_t& i) {
  std::size_t j = i;
  if (j < s.size() && (s[j] == '-' || s[j] == '+')) ++j;
  const std::size_t digits = j;
  while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
  if (j == digits) return std::nullopt;
  const long v = std::strtol(s.substr(i, j - i).c_str(), nullptr, 10);
  i = j;
  return v;
}

}  // namespace

Ssc32Emulator::Ssc32Emulator(std::function<double()> clock)
    : clock_(clock ? std::move(clock) : std::function<double()>(SteadySeconds)) {}

double Ssc32Emulator::PulseAt(const Channel& c, double t) const {
  if (c.duration <= 0 || t >= c.t0 + c.duration) return c.target_us;
  const double s = std::clamp((t - c.t0) / c.duration, 0.0, 1.0);
  return c.start_us + s * (c.target_us - c.start_us);
}

std::optional<double> Ssc32Emulator::PulseNow(int channel) const {
  if (channel < 0 || channel > 31 || !channels_[channel].on) return std::nullopt;
  return std::clamp(PulseAt(channels_[channel], Now()) + offsets_us_[channel], 500.0, 2500.0);
}

std::optional<bool> Ssc32Emulator::OutputLevel(int channel) const {
  if (channel < 0 || channel > 31) return std::nullopt;
  return levels_[channel];
}

void Ssc32Emulator::SetInput(char input, bool high) {
  const int i = std::toupper(static_cast<unsigned char>(input)) - 'A';
  if (i < 0 || i >= 6) throw std::invalid_argument("SSC-32 emulator: digital inputs are A-F");
  input_high_[i] = high;
  if (!high) input_went_low_[i] = true;
}

void Ssc32Emulator::SetAnalog(char input, double volts) {
  const int i = std::toupper(static_cast<unsigned char>(input)) - 'A';
  if (i < 0 || i >= 8) throw std::invalid_argument("SSC-32 emulator: analog inputs are A-H");
  if (!(volts >= 0 && volts <= 5)) throw std::invalid_argument("SSC-32 emulator: 0-5 V");
  analog_volts_[i] = volts;
}

bool Ssc32Emulator::Moving() const {
  const double t = Now();
  for (const auto& c : channels_) {
    if (c.on && c.duration > 0 && t < c.t0 + c.duration) return true;
  }
  return false;
}

std::string Ssc32Emulator::Receive(std::string_view bytes) {
  std::string reply;
  for (const char ch : bytes) {
    if (ch == '\r') {
      lines_.push_back(pending_);
      reply += Execute(pending_);
      pending_.clear();
    } else if (ch == 27) {  // ESC cancels the line
      pending_.clear();
    } else if (ch == ' ' || ch == '\t' || ch == '\n') {
      // The board ignores white space and LF.
    } else {
      pending_ += static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    }
  }
  return reply;
}

std::string Ssc32Emulator::Execute(const std::string& line) {
  if (line.empty()) return "";
  if (line.rfind("STOP", 0) == 0) {
    std::size_t i = 4;
    const auto ch = ReadNumber(line, i);
    if (ch && *ch >= 0 && *ch <= 31) {
      Channel& c = channels_[*ch];
      const double t = Now();
      c.target_us = c.start_us = PulseAt(c, t);
      // Q keeps reporting the move as running until its original time has passed.
    } else {
      errors_.push_back("bad STOP channel in '" + line + "'");
    }
    return "";
  }
  if (line == "RDFLT") {
    registers_.fill(0);
    return "OK\r";
  }
  if (line[0] == 'R' && line.size() > 1 && std::isdigit(static_cast<unsigned char>(line[1]))) {
    std::size_t i = 1;
    const auto r = ReadNumber(line, i);
    const bool valid = r && *r >= 0 && *r < static_cast<long>(registers_.size());
    if (i < line.size() && line[i] == '=') {  // a write: no reply
      ++i;
      const auto v = ReadNumber(line, i);
      if (valid && v) {
        registers_[static_cast<std::size_t>(*r)] = static_cast<int>(*v);
      } else {
        errors_.push_back("bad register write '" + line + "'");
      }
      return "";
    }
    if (!valid) errors_.push_back("bad register '" + line + "'");
    return std::to_string(valid ? registers_[static_cast<std::size_t>(*r)] : 0) + "\r";
  }
  if (line[0] == '#') {
    ExecuteHashLine(line);
    return "";
  }
  return ExecuteQueries(line);
}

// Queries, several to a line ("QP0QP1", "ABCD", "VAVB"), one answer each, in order.
std::string Ssc32Emulator::ExecuteQueries(const std::string& line) {
  std::string out;
  std::size_t i = 0;
  while (i < line.size()) {
    if (line.compare(i, 3, "VER") == 0) {
      out += "SSC32-V2.50USB-EMULATOR\r";
      i += 3;
    } else if (line.compare(i, 2, "QP") == 0) {
      i += 2;
      const auto ch = ReadNumber(line, i);
      std::optional<double> pw;
      if (ch && *ch >= 0 && *ch <= 31) {
        pw = PulseNow(static_cast<int>(*ch));
      } else {
        errors_.push_back("bad QP channel in '" + line + "'");
      }
      // A channel sending no pulses (unused, off, or a discrete output) answers 0.
      out += static_cast<char>(pw ? static_cast<unsigned char>(std::lround(*pw / 10.0)) : 0);
      if (!ch) break;
    } else if (line[i] == 'Q') {
      out += Moving() ? "+" : ".";
      ++i;
    } else if (line[i] == 'V' && i + 1 < line.size() && line[i + 1] >= 'A' && line[i + 1] <= 'H') {
      // One binary byte, volts × 256 / 5 (User Guide p. 33).
      const double v = analog_volts_[static_cast<std::size_t>(line[i + 1] - 'A')];
      out += static_cast<char>(static_cast<unsigned char>(std::min(255.0, std::floor(v * 256.0 / 5.0))));
      i += 2;
    } else if (line[i] >= 'A' && line[i] <= 'F') {
      const std::size_t k = static_cast<std::size_t>(line[i] - 'A');
      if (i + 1 < line.size() && line[i + 1] == 'L') {
        // Latched: '0' when the input has been low since the last latched read.
        out += (input_went_low_[k] || !input_high_[k]) ? '0' : '1';
        input_went_low_[k] = !input_high_[k];
        i += 2;
      } else {
        out += input_high_[k] ? '1' : '0';
        ++i;
      }
    } else {
      errors_.push_back("unknown command '" + line + "'");
      break;
    }
  }
  return out;
}

// "#" lines: a group move "#<ch>P<pw>[S<spd>] ... [T<time>]", pulse offsets "#<ch>PO<us>",
// discrete outputs "#<ch>H", "#<ch>L" and byte outputs "#<bank>:<value>".
void Ssc32Emulator::ExecuteHashLine(const std::string& line) {
  struct Item {
    int channel;
    double pulse;
    std::optional<double> speed;
  };
  std::vector<Item> items;
  std::optional<double> time_ms;
  std::size_t i = 0;
  while (i < line.size()) {
    if (line[i] == '#') {
      ++i;
      const auto ch = ReadNumber(line, i);
      if (!ch || *ch < 0 || *ch > 31 || i >= line.size()) {
        errors_.push_back("bad channel in '" + line + "'");
        return;
      }
      const int n = static_cast<int>(*ch);
      if (line[i] == ':') {  // byte output: bank 0-3 is pins 8·bank … 8·bank+7, bit 0 first
        ++i;
        const auto v = ReadNumber(line, i);
        if (n > 3 || !v || *v < 0 || *v > 255) {
          errors_.push_back("bad byte output in '" + line + "'");
          return;
        }
        for (int b = 0; b < 8; ++b) {
          channels_[8 * n + b] = Channel{};
          levels_[8 * n + b] = ((*v >> b) & 1) != 0;
        }
        continue;
      }
      if (line[i] == 'H' || line[i] == 'L') {
        channels_[n] = Channel{};
        levels_[n] = line[i] == 'H';
        ++i;
        continue;
      }
      if (line.compare(i, 2, "PO") == 0) {
        i += 2;
        const auto off = ReadNumber(line, i);
        if (!off || *off < -100 || *off > 100) {
          errors_.push_back("pulse offset outside -100..100 us in '" + line + "'");
          return;
        }
        offsets_us_[n] = static_cast<int>(*off);
        continue;
      }
      if (line[i] != 'P') {
        errors_.push_back("missing P in '" + line + "'");
        return;
      }
      ++i;
      const auto pw = ReadNumber(line, i);
      if (!pw) {
        errors_.push_back("missing pulse width in '" + line + "'");
        return;
      }
      Item it{n, static_cast<double>(*pw), std::nullopt};
      if (i < line.size() && line[i] == 'S') {
        ++i;
        const auto s = ReadNumber(line, i);
        if (s && *s > 0) it.speed = static_cast<double>(*s);
      }
      items.push_back(it);
    } else if (line[i] == 'T') {
      ++i;
      const auto t = ReadNumber(line, i);
      if (!t || *t < 0 || *t > 65535) {
        errors_.push_back("bad T in '" + line + "'");
        return;
      }
      time_ms = static_cast<double>(*t);
    } else {
      errors_.push_back("unexpected '" + std::string(1, line[i]) + "' in '" + line + "'");
      return;
    }
  }
  const double t = Now();
  double duration = time_ms.value_or(0.0) / 1000.0;
  for (const auto& it : items) {
    const Channel& c = channels_[it.channel];
    if (c.on && it.speed) {
      duration = std::max(duration, std::abs(it.pulse - PulseAt(c, t)) / *it.speed);
    }
  }
  for (const auto& it : items) {
    Channel& c = channels_[it.channel];
    if (it.pulse == 0) {  // P0 switches the output off (reported by users, undocumented)
      c = Channel{};
      continue;
    }
    levels_[it.channel].reset();
    const double target = std::clamp(it.pulse, 500.0, 2500.0);
    if (!c.on) {
      // First pulse on a channel: the board does not know where the servo is; it jumps.
      c = Channel{true, target, target, t, 0.0};
      continue;
    }
    c.start_us = PulseAt(c, t);
    c.target_us = target;
    c.t0 = t;
    c.duration = duration;
  }
}

PtyEmulator::PtyEmulator() {
  master_fd_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_fd_ < 0 || ::grantpt(master_fd_) != 0 || ::unlockpt(master_fd_) != 0) {
    const int e = errno;
    if (master_fd_ >= 0) ::close(master_fd_);
    throw std::runtime_error(std::string("cannot open a pseudo-terminal (") + std::strerror(e) + ")");
  }
  char name[128];
  if (::ptsname_r(master_fd_, name, sizeof name) != 0) {
    ::close(master_fd_);
    throw std::runtime_error("cannot name the pseudo-terminal");
  }
  device_ = name;
  // Raw mode on the master's line so no byte is translated.
  termios tio{};
  if (::tcgetattr(master_fd_, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::tcsetattr(master_fd_, TCSANOW, &tio);
  }
  thread_ = std::thread([this] { Serve(); });
}

PtyEmulator::~PtyEmulator() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  ::close(master_fd_);
}

void PtyEmulator::With(const std::function<void(Ssc32Emulator&)>& f) {
  std::lock_guard<std::mutex> lock(mutex_);
  f(emulator_);
}

void PtyEmulator::Serve() {
  char buf[256];
  while (!stop_) {
    pollfd p{master_fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, 20);
    if (r > 0 && !(p.revents & POLLIN)) {
      // No client has the device open (POLLHUP): wait without spinning.
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (r <= 0) continue;
    const ssize_t n = ::read(master_fd_, buf, sizeof buf);
    if (n <= 0) continue;
    std::string reply;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      reply = emulator_.Receive(std::string_view(buf, static_cast<std::size_t>(n)));
    }
    if (!reply.empty() && reply_delay_s_ > 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(reply_delay_s_.load()));
    }
    if (garbage_) reply.assign(reply.size(), '\xFF');
    if (!reply.empty() && !mute_) {
      ssize_t done = 0;
      while (done < static_cast<ssize_t>(reply.size())) {
        const ssize_t w = ::write(master_fd_, reply.data() + done, reply.size() - done);
        if (w <= 0) break;
        done += w;
      }
    }
  }
}

}  // namespace tofarm::control
