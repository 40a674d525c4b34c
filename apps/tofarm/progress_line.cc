#include "apps/tofarm/progress_line.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace tofarm::apps {
namespace {

std::string Seconds(double s) {
  char buf[32];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  } else {
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  }
  return buf;
}

}  // namespace

ProgressLine::Mode ProgressLine::ModeFor(bool quiet, std::FILE* stream) {
  if (quiet) return Mode::kOff;
  return isatty(fileno(stream)) ? Mode::kTerminal : Mode::kLog;
}

std::string FormatProgress(const std::string& what, const std::string& phase, int k, int n, double elapsed_s,
                           std::optional<double> left_s) {
  std::string line = what + ": " + phase;
  if (n > 0) line += "  step " + std::to_string(k) + "/" + std::to_string(n);
  line += "  elapsed " + Seconds(elapsed_s);
  if (n > 0) {
    if (left_s) {
      line += "  left ~" + Seconds(std::max(0.0, *left_s));
    } else {
      line += "  left ?";
    }
  }
  return line;
}

ProgressLine::ProgressLine(std::string what, Mode mode, std::FILE* out, std::function<double()> clock)
    : what_(std::move(what)), mode_(mode), out_(out), clock_(std::move(clock)) {
  if (!clock_) {
    clock_ = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    };
  }
  start_s_ = clock_();
}

ProgressLine::~ProgressLine() {
  if (line_open_) std::fputc('\n', out_);
}

void ProgressLine::Update(const std::string& phase, int k, int n) {
  if (mode_ == Mode::kOff) return;
  const double now = clock_();
  const double elapsed = now - start_s_;
  if (first_k_ < 0) {
    first_k_ = k;
    first_s_ = now;
  }
  if (mode_ == Mode::kTerminal) {
    std::optional<double> left;
    if (n > 0 && k > first_k_) left = (now - first_s_) / (k - first_k_) * (n - k);
    std::fprintf(out_, "\r%s\x1b[K", FormatProgress(what_, phase, k, n, elapsed, left).c_str());
    std::fflush(out_);
    line_open_ = true;
    return;
  }
  if (phase == phase_) return;
  phase_ = phase;
  if (n > 0) {
    std::fprintf(out_, "%s: %s (step %d of %d, %s elapsed)\n", what_.c_str(), phase.c_str(), k, n, Seconds(elapsed).c_str());
  } else {
    std::fprintf(out_, "%s: %s (%s elapsed)\n", what_.c_str(), phase.c_str(), Seconds(elapsed).c_str());
  }
  std::fflush(out_);
}

void ProgressLine::Note(const std::string& line) {
  if (mode_ == Mode::kOff) return;
  if (line_open_) std::fprintf(out_, "\r\x1b[K");
  std::fprintf(out_, "%s\n", line.c_str());
  line_open_ = false;
  std::fflush(out_);
}

void ProgressLine::Finish() {
  if (mode_ == Mode::kOff || finished_) return;
  finished_ = true;
  const double elapsed = clock_() - start_s_;
  if (mode_ == Mode::kTerminal) {
    if (line_open_) std::fputc('\n', out_);
    line_open_ = false;
  } else {
    std::fprintf(out_, "%s: done in %s\n", what_.c_str(), Seconds(elapsed).c_str());
  }
  std::fflush(out_);
}

}  // namespace tofarm::apps
