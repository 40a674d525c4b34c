#pragma once
/// Progress of long commands (`calibrate`, `pick`, `precision`) on standard error: on a
/// terminal one line rewritten in place (phase, step k of n, elapsed, estimated time left);
/// otherwise (a log, CI) one line when each phase starts and one at the end; nothing with
/// --quiet. Standard output (--json) never receives any of it.

#include <chrono>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>

namespace tofarm::apps {

class ProgressLine {
 public:
  enum class Mode { kOff, kTerminal, kLog };
  /// kOff when `quiet`, kTerminal when `stream` is a terminal, else kLog.
  static Mode ModeFor(bool quiet, std::FILE* stream);

  /// `what` names the command ("calibrate"); `clock` gives seconds (tests pass their own).
  ProgressLine(std::string what, Mode mode, std::FILE* out = stderr, std::function<double()> clock = {});
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  Mode mode() const { return mode_; }
  /// Step `k` of `n` (1-based, done) within `phase`; n = 0: no count (a phase only).
  void Update(const std::string& phase, int k, int n);
  /// A message on its own line (a skipped pose), in every mode but kOff.
  void Note(const std::string& line);
  /// Ends the display: the terminal's line is finished, the log gets "done in X s".
  void Finish();

 private:
  std::string what_;
  Mode mode_;
  std::FILE* out_;
  std::function<double()> clock_;
  double start_s_ = 0;
  // The first step seen and when: the time left is extrapolated from the steps since, so the
  // set-up before the first step does not count.
  int first_k_ = -1;
  double first_s_ = 0;
  std::string phase_;
  bool line_open_ = false;
  bool finished_ = false;
};

/// The terminal line: "calibrate: sweep shoulder  step 14/47  elapsed 3.2 s  left ~7.0 s";
/// "left ?" while `left_s` is unknown (before a second step).
std::string FormatProgress(const std::string& what, const std::string& phase, int k, int n, double elapsed_s,
                           std::optional<double> left_s);

}  // namespace tofarm::apps
