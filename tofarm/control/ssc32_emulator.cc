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
  return PulseAt(channels_[channel], Now());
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
  if (line == "Q") return Moving() ? "+" : ".";
  if (line == "VER") return "SSC32-V2.50USB-EMULATOR\r";
  if (line.rfind("QP", 0) == 0) {
    std::string out;
    std::size_t i = 2;
    // Several QP in one line answer one byte each: "QP0QP1".
    for (;;) {
      const auto ch = ReadNumber(line, i);
      if (!ch || *ch < 0 || *ch > 31) {
        errors_.push_back("bad QP channel in '" + line + "'");
        return out;
      }
      const auto pw = PulseNow(static_cast<int>(*ch));
      out += static_cast<char>(pw ? static_cast<unsigned char>(std::lround(*pw / 10.0)) : 0);
      if (line.compare(i, 2, "QP") != 0) break;
      i += 2;
    }
    return out;
  }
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
  if (line[0] != '#') {
    errors_.push_back("unknown command '" + line + "'");
    return "";
  }
  // A group move: #<ch>P<pw>[S<spd>] ... [T<time>]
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
      if (!ch || *ch < 0 || *ch > 31 || i >= line.size() || line[i] != 'P') {
        errors_.push_back("bad channel or missing P in '" + line + "'");
        return "";
      }
      ++i;
      const auto pw = ReadNumber(line, i);
      if (!pw) {
        errors_.push_back("missing pulse width in '" + line + "'");
        return "";
      }
      Item it{static_cast<int>(*ch), static_cast<double>(*pw), std::nullopt};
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
        return "";
      }
      time_ms = static_cast<double>(*t);
    } else {
      errors_.push_back("unexpected '" + std::string(1, line[i]) + "' in '" + line + "'");
      return "";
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
  return "";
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
    if (r <= 0 || !(p.revents & POLLIN)) continue;
    const ssize_t n = ::read(master_fd_, buf, sizeof buf);
    if (n <= 0) continue;
    std::string reply;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      reply = emulator_.Receive(std::string_view(buf, static_cast<std::size_t>(n)));
    }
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
