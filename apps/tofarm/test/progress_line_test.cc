// The progress display: the terminal line's text, the log's one line per phase, --quiet.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "apps/tofarm/progress_line.h"

namespace tofarm::apps {
namespace {

std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  char buf[256];
  while (const std::size_t n = std::fread(buf, 1, sizeof buf, f)) text.append(buf, n);
  return text;
}

TEST(ProgressLineTest, TheTerminalLineSaysPhaseStepElapsedAndTimeLeft) {
  EXPECT_EQ(FormatProgress("calibrate", "sweep shoulder", 10, 40, 5.0, 15.0),
            "calibrate: sweep shoulder  step 10/40  elapsed 5.0 s  left ~15.0 s");
  EXPECT_EQ(FormatProgress("pick", "open", 1, 6, 0.25, std::nullopt), "pick: open  step 1/6  elapsed 0.2 s  left ?");
  EXPECT_EQ(FormatProgress("pick", "finding the object", 0, 0, 75, std::nullopt),
            "pick: finding the object  elapsed 1m15s");
}

TEST(ProgressLineTest, ATerminalGetsOneLineRewrittenInPlace) {
  std::FILE* f = std::tmpfile();
  double now = 0;
  {
    ProgressLine line("calibrate", ProgressLine::Mode::kTerminal, f, [&] { return now; });
    now = 3;  // set-up before the first step: not in the time left
    line.Update("probe", 1, 4);
    now = 4;
    line.Update("probe", 2, 4);
    line.Finish();
  }
  const std::string text = Contents(f);
  EXPECT_EQ(text, "\rcalibrate: probe  step 1/4  elapsed 3.0 s  left ?\x1b[K"
                  "\rcalibrate: probe  step 2/4  elapsed 4.0 s  left ~2.0 s\x1b[K\n");
  std::fclose(f);
}

TEST(ProgressLineTest, ALogGetsOneLinePerPhaseAndTheEnd) {
  std::FILE* f = std::tmpfile();
  double now = 0;
  ProgressLine line("calibrate", ProgressLine::Mode::kLog, f, [&] { return now; });
  for (int k = 1; k <= 6; ++k) {
    now = k;
    line.Update(k <= 3 ? "probe" : "base", k, 6);
  }
  line.Note("pose 6/6 skipped: the camera failed twice");
  line.Finish();
  EXPECT_EQ(Contents(f),
            "calibrate: probe (step 1 of 6, 1.0 s elapsed)\n"
            "calibrate: base (step 4 of 6, 4.0 s elapsed)\n"
            "pose 6/6 skipped: the camera failed twice\n"
            "calibrate: done in 6.0 s\n");
  std::fclose(f);
}

TEST(ProgressLineTest, QuietPrintsNothing) {
  std::FILE* f = std::tmpfile();
  ProgressLine line("calibrate", ProgressLine::ModeFor(true, f), f);
  line.Update("probe", 1, 2);
  line.Note("x");
  line.Finish();
  EXPECT_EQ(Contents(f), "");
  // A file is not a terminal.
  EXPECT_EQ(ProgressLine::ModeFor(false, f), ProgressLine::Mode::kLog);
  std::fclose(f);
}

}  // namespace
}  // namespace tofarm::apps
