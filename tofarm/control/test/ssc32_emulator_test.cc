#include "tofarm/control/ssc32_emulator.h"

#include <gtest/gtest.h>

namespace tofarm::control {
namespace {

struct FakeClock {
  double t = 100.0;
};

TEST(Ssc32EmulatorTest, FirstMoveJumpsLaterMovesTakeTheirTime) {
  FakeClock clock;
  Ssc32Emulator emu([&] { return clock.t; });
  EXPECT_FALSE(emu.PulseNow(0).has_value());
  EXPECT_EQ(emu.Receive("#0P1500T1000\r"), "");
  EXPECT_DOUBLE_EQ(*emu.PulseNow(0), 1500);  // first pulse: T ignored
  EXPECT_EQ(emu.Receive("Q\r"), ".");
  emu.Receive("#0 p1700 t1000\r");  // white space ignored, lower case accepted
  EXPECT_EQ(emu.Receive("Q\r"), "+");
  clock.t += 0.5;
  EXPECT_NEAR(*emu.PulseNow(0), 1600, 1e-9);
  clock.t += 0.5;
  EXPECT_EQ(emu.Receive("Q\r"), ".");
  EXPECT_DOUBLE_EQ(*emu.PulseNow(0), 1700);
}

TEST(Ssc32EmulatorTest, GroupMovesStartAndEndTogetherWithSpeedCeilings) {
  FakeClock clock;
  Ssc32Emulator emu([&] { return clock.t; });
  emu.Receive("#0P1000#1P1000\r");
  // Channel 1 at S500 needs 2 s for 1000 us, longer than T1000: the group takes 2 s.
  emu.Receive("#0P1500#1P2000S500T1000\r");
  clock.t += 1.0;
  EXPECT_NEAR(*emu.PulseNow(0), 1250, 1e-9);
  EXPECT_NEAR(*emu.PulseNow(1), 1500, 1e-9);
  clock.t += 1.0;
  EXPECT_EQ(emu.Receive("Q\r"), ".");
}

TEST(Ssc32EmulatorTest, AnswersQpAndVerAndCancelsOnEscape) {
  FakeClock clock;
  Ssc32Emulator emu([&] { return clock.t; });
  emu.Receive("#4P1230\r");
  const std::string qp = emu.Receive("QP4\r");
  ASSERT_EQ(qp.size(), 1u);
  EXPECT_EQ(static_cast<unsigned char>(qp[0]), 123);
  EXPECT_EQ(emu.Receive("QP4QP5\r").size(), 2u);
  EXPECT_NE(emu.Receive("VER\r").find("SSC32"), std::string::npos);
  emu.Receive("#4P2000\x1b");  // cancelled
  EXPECT_DOUBLE_EQ(*emu.PulseNow(4), 1230);
  emu.Receive("#4P3000\r");  // out of range: the board clamps to 2500
  EXPECT_DOUBLE_EQ(*emu.PulseNow(4), 2500);
  emu.Receive("#4P0\r");  // switches the output off
  EXPECT_FALSE(emu.PulseNow(4).has_value());
}

TEST(Ssc32EmulatorTest, RecordsWhatItCannotParse) {
  Ssc32Emulator emu;
  emu.Receive("#40P1500\r");
  emu.Receive("HELLO\r");
  emu.Receive("#1P\r");
  EXPECT_EQ(emu.errors().size(), 3u);
}

}  // namespace
}  // namespace tofarm::control
