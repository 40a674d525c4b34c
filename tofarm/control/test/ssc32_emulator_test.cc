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

TEST(Ssc32EmulatorTest, AnswersTheInputQueriesAndRegistersABoardAnswers) {
  Ssc32Emulator emu;
  EXPECT_EQ(emu.Receive("A\r"), "1");  // the weak pull-up: an open input reads high
  for (const char input : {'A', 'C', 'D', 'E'}) emu.SetInput(input, false);
  EXPECT_EQ(emu.Receive("A B C D E F\r"), "010001");  // one ASCII answer each, in order
  // Latched: '0' once the input has been low since the last latched read, even if high now;
  // the read resets the latch.
  emu.SetInput('C', true);
  EXPECT_EQ(emu.Receive("CL\r"), "0");
  EXPECT_EQ(emu.Receive("CL\r"), "1");
  emu.SetInput('C', false);
  emu.SetInput('C', true);
  EXPECT_EQ(emu.Receive("C\r"), "1");
  EXPECT_EQ(emu.Receive("CL\r"), "0");
  EXPECT_EQ(emu.Receive("CL\r"), "1");
  EXPECT_EQ(emu.Receive("AL BL\r"), "01");
  // Analog: one binary byte, volts × 256 / 5.
  emu.SetAnalog('A', 2.5);
  emu.SetAnalog('H', 5.0);
  const std::string v = emu.Receive("VA VB VH\r");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(static_cast<unsigned char>(v[0]), 128);
  EXPECT_EQ(static_cast<unsigned char>(v[1]), 0);
  EXPECT_EQ(static_cast<unsigned char>(v[2]), 255);
  EXPECT_THROW(emu.SetInput('G', true), std::invalid_argument);
  EXPECT_EQ(emu.Receive("R4=960\r"), "");
  EXPECT_EQ(emu.Receive("R4\r"), "960\r");
  EXPECT_EQ(emu.Receive("RDFLT\r"), "OK\r");
  EXPECT_EQ(emu.Receive("R4\r"), "0\r");
  EXPECT_TRUE(emu.errors().empty()) << emu.errors().front();
}

TEST(Ssc32EmulatorTest, QpOfAnUnusedOrBadChannelStillAnswersOneByte) {
  Ssc32Emulator emu;
  EXPECT_EQ(emu.Receive("QP7\r"), std::string(1, '\0'));
  EXPECT_EQ(emu.Receive("QP40\r"), std::string(1, '\0'));
  EXPECT_EQ(emu.errors().size(), 1u);
  EXPECT_EQ(emu.Receive("QP7QP40QP8\r").size(), 3u);
}

TEST(Ssc32EmulatorTest, AppliesPulseOffsetsAndDiscreteOutputs) {
  FakeClock clock;
  Ssc32Emulator emu([&] { return clock.t; });
  emu.Receive("#2P1500\r");
  emu.Receive("#2 PO 50\r");
  EXPECT_EQ(emu.OffsetUs(2), 50);
  EXPECT_DOUBLE_EQ(*emu.PulseNow(2), 1550);
  EXPECT_EQ(static_cast<unsigned char>(emu.Receive("QP2\r")[0]), 155);
  emu.Receive("#2PO-150\r");  // beyond ±100 µs: refused, the offset stays
  EXPECT_EQ(emu.OffsetUs(2), 50);
  EXPECT_EQ(emu.errors().size(), 1u);
  emu.Receive("#2PO-100\r");
  EXPECT_DOUBLE_EQ(*emu.PulseNow(2), 1400);

  emu.Receive("#3P1500\r");
  emu.Receive("#3H #4L\r");
  EXPECT_EQ(emu.OutputLevel(3), std::optional<bool>(true));
  EXPECT_EQ(emu.OutputLevel(4), std::optional<bool>(false));
  EXPECT_FALSE(emu.PulseNow(3).has_value());  // a level, not pulses
  EXPECT_EQ(emu.Receive("QP3\r"), std::string(1, '\0'));
  emu.Receive("#1:5\r");  // bank 1 = pins 8-15, bit 0 first
  EXPECT_EQ(emu.OutputLevel(8), std::optional<bool>(true));
  EXPECT_EQ(emu.OutputLevel(9), std::optional<bool>(false));
  EXPECT_EQ(emu.OutputLevel(10), std::optional<bool>(true));
  emu.Receive("#3P1600T1000\r");  // pulses again: the board does not know the servo, it jumps
  EXPECT_FALSE(emu.OutputLevel(3).has_value());
  EXPECT_DOUBLE_EQ(*emu.PulseNow(3), 1600);
}

}  // namespace
}  // namespace tofarm::control
