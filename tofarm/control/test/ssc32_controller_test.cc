#include "tofarm/control/ssc32_controller.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string_view>

#include "tofarm/control/serial_port.h"
#include "tofarm/control/ssc32_emulator.h"

namespace tofarm::control {
namespace {

struct FakeClock {
  double t = 100.0;
};

TEST(Ssc32ControllerTest, SendsFirstCommandWithoutTimeThenTimedGroupMoves) {
  Ssc32Emulator emu;
  EmulatorLink link(emu);
  Ssc32Controller ctl(link);
  ctl.Move({{0, 1500}, {1, 1500}}, 1.0);
  ctl.Move({{0, 1600}, {1, 1400}, {2, 1500}}, 0.05);
  // The board is asked about each channel before its first move (QP); none is driven.
  const std::vector<std::string> expected = {"QP0", "QP1", "#0P1500#1P1500", "QP2", "#2P1500",
                                             "#0P1600#1P1400T50"};
  EXPECT_EQ(emu.lines(), expected);
  EXPECT_TRUE(ctl.WaitUntilDone(2.0));
  EXPECT_DOUBLE_EQ(*emu.PulseNow(0), 1600);
  EXPECT_DOUBLE_EQ(*ctl.QueryPulse(1), 1400);
}

TEST(Ssc32ControllerTest, RejectsPulsesOutsideTheChannelLimitsAndSendsNothing) {
  Ssc32Emulator emu;
  EmulatorLink link(emu);
  Ssc32Options opt;
  opt.channel_limits_us[1] = {900, 2100};
  Ssc32Controller ctl(link, opt);
  try {
    ctl.Move({{0, 1500}, {1, 2200}}, 1.0);
    FAIL() << "expected a rejection";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("channel 1 pulse 2200"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(emu.lines().empty());
  EXPECT_THROW(ctl.Move({{0, 1500}, {0, 1600}}, 1.0), std::invalid_argument);
  EXPECT_THROW(ctl.Move({{0, 1500}}, -1.0), std::invalid_argument);
  opt.channel_limits_us[1] = {2100, 900};
  EXPECT_THROW(Ssc32Controller(link, opt), std::invalid_argument);
}

TEST(Ssc32ControllerTest, DrivesTheEmulatorThroughARealSerialPort) {
  PtyEmulator pty;
  SerialPort port(pty.device(), 9600);
  Ssc32Options opt;
  opt.poll_interval_s = 0.005;
  Ssc32Controller ctl(port, opt);
  const auto version = ctl.Version();
  ASSERT_TRUE(version.has_value()) << ctl.last_error();
  EXPECT_NE(version->find("SSC32"), std::string::npos);
  ctl.Move({{0, 1500}}, 0.0);
  ctl.Move({{0, 1800}}, 0.15);
  double pulse_mid = 0;
  pty.With([&](Ssc32Emulator& e) { pulse_mid = e.PulseNow(0).value_or(0); });
  EXPECT_LT(pulse_mid, 1800);  // still on its way
  EXPECT_TRUE(ctl.WaitUntilDone(2.0)) << ctl.last_error();
  pty.With([](Ssc32Emulator& e) { EXPECT_DOUBLE_EQ(*e.PulseNow(0), 1800); });
  EXPECT_DOUBLE_EQ(*ctl.QueryPulse(0), 1800);
}

TEST(Ssc32ControllerTest, ASilentBoardIsATimeoutWithAReasonNotACrash) {
  PtyEmulator pty;
  pty.SetMute(true);
  SerialPort port(pty.device(), 115200);
  Ssc32Options opt;
  opt.reply_timeout_s = 0.02;
  opt.late_reply_limit_s = 0.05;
  Ssc32Controller ctl(port, opt);
  EXPECT_FALSE(ctl.WaitUntilDone(0.1));
  EXPECT_NE(ctl.last_error().find("no reply to Q"), std::string::npos) << ctl.last_error();
  EXPECT_FALSE(ctl.Version().has_value());
  EXPECT_FALSE(ctl.QueryPulse(3).has_value());
}

TEST(Ssc32ControllerTest, AfterARestartTimesTheFirstMoveOfAChannelTheBoardDrives) {
  FakeClock clock;
  Ssc32Emulator emu([&] { return clock.t; });
  EmulatorLink link(emu);
  {
    Ssc32Controller before(link);
    before.Move({{0, 1500}, {1, 1500}}, 1.0);
  }
  // The program restarts; the board kept driving channels 0 and 1.
  Ssc32Controller after(link);
  const std::size_t sent = emu.lines().size();
  after.Move({{0, 1700}, {1, 1300}, {2, 1500}}, 1.0);
  const std::vector<std::string> tail(emu.lines().begin() + static_cast<long>(sent), emu.lines().end());
  const std::vector<std::string> expected = {"QP0", "QP1", "QP2", "#2P1500", "#0P1700#1P1300T1000"};
  EXPECT_EQ(tail, expected);
  EXPECT_DOUBLE_EQ(*emu.PulseNow(0), 1500);  // no jump: it starts a 1 s move
  clock.t += 0.5;
  EXPECT_NEAR(*emu.PulseNow(0), 1600, 1e-9);
  EXPECT_NEAR(*emu.PulseNow(1), 1400, 1e-9);
}

TEST(Ssc32ControllerTest, RefusesAFirstMoveWhenTheBoardDoesNotSayWhatItDrives) {
  PtyEmulator pty;
  pty.SetMute(true);
  SerialPort port(pty.device(), 115200);
  Ssc32Options opt;
  opt.reply_timeout_s = 0.02;
  opt.late_reply_limit_s = 0.05;
  Ssc32Controller ctl(port, opt);
  try {
    ctl.Move({{0, 1500}}, 1.0);
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot tell whether the board drives channel 0"), std::string::npos)
        << e.what();
  }
  pty.With([](Ssc32Emulator& e) {
    for (const std::string& line : e.lines()) EXPECT_NE(line[0], '#') << line;
    EXPECT_FALSE(e.PulseNow(0).has_value());
  });
}

TEST(Ssc32ControllerTest, ALateReplyIsNeverReadAsTheNextQuerysAnswer) {
  PtyEmulator pty;
  SerialPort port(pty.device(), 115200);
  Ssc32Options opt;
  opt.reply_timeout_s = 0.03;
  Ssc32Controller ctl(port, opt);
  ctl.Move({{0, 1000}, {1, 2000}}, 0.0);
  // The answer to QP0 comes 80 ms late, after the driver gave up on it at 30 ms and after a
  // wait for a quiet line of one timeout would have ended.
  pty.SetReplyDelay(0.08);
  EXPECT_FALSE(ctl.QueryPulse(0).has_value());
  pty.SetReplyDelay(0.0);
  const auto pw1 = ctl.QueryPulse(1);
  ASSERT_TRUE(pw1.has_value()) << ctl.last_error();
  EXPECT_DOUBLE_EQ(*pw1, 2000);  // channel 1's answer, not channel 0's late 1000
  EXPECT_DOUBLE_EQ(*ctl.QueryPulse(0), 1000);
}

TEST(Ssc32ControllerTest, RefusesMoveTimesTheBoardWouldRoundToFullSpeed) {
  Ssc32Emulator emu;
  EmulatorLink link(emu);
  Ssc32Controller ctl(link);
  ctl.Move({{0, 1500}}, 0.0);
  try {
    ctl.Move({{0, 1600}}, 0.0004);
    FAIL() << "expected a refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("T0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ctl.Move({{0, 1600}}, 0.0009), std::invalid_argument);
  EXPECT_EQ(emu.lines().back(), "#0P1500");  // nothing sent for the refused moves
  ctl.Move({{0, 1600}}, 0.001);
  EXPECT_EQ(emu.lines().back(), "#0P1600T1");
  ctl.Move({{0, 1700}}, 0.0);  // full speed, asked for explicitly
  EXPECT_EQ(emu.lines().back(), "#0P1700T0");
}

TEST(Ssc32ControllerTest, StopSendsOneStopPerChannelAndTheServoHoldsWhereItWas) {
  FakeClock clock;
  Ssc32Emulator emu([&] { return clock.t; });
  EmulatorLink link(emu);
  Ssc32Controller ctl(link);
  ctl.Move({{0, 1000}, {1, 1000}}, 0.0);
  ctl.Move({{0, 2000}, {1, 2000}}, 2.0);
  clock.t += 0.5;
  ctl.Stop({0, 1});
  EXPECT_EQ(emu.lines().back(), "STOP1");
  clock.t += 1.0;
  EXPECT_NEAR(*emu.PulseNow(0), 1250, 1e-9);
  EXPECT_NEAR(*emu.PulseNow(1), 1250, 1e-9);
}

// Answers every write with the bytes it was given, in order (a board out of step).
class ScriptedLink final : public ByteStream {
 public:
  explicit ScriptedLink(std::string replies) : replies_(std::move(replies)) {}
  void Write(std::string_view bytes) override { written += bytes; }
  std::optional<char> ReadByte(double) override {
    if (replies_.empty()) return std::nullopt;
    const char c = replies_.front();
    replies_.erase(replies_.begin());
    return c;
  }
  void DiscardInput() override {}
  std::string name() const override { return "scripted link"; }
  std::string written;

 private:
  std::string replies_;
};

TEST(Ssc32ControllerTest, AnAnswerNoQueryCanGiveIsAnErrorAndTheLineIsDrainedBeforeTheNext) {
  // QP answers 30 (300 us: not a pulse the board sends), then a stray byte, then '.'.
  ScriptedLink link(std::string("\x1e") + "\x7f" + ".");
  Ssc32Options opt;
  opt.late_reply_limit_s = 0.01;
  Ssc32Controller ctl(link, opt);
  EXPECT_FALSE(ctl.QueryPulse(0).has_value());
  EXPECT_NE(ctl.last_error().find("not a pulse width"), std::string::npos) << ctl.last_error();
  // The next query first drains what is left (the stray byte and the '.'), then asks.
  EXPECT_FALSE(ctl.WaitUntilDone(0.0));
  EXPECT_NE(ctl.last_error().find("no reply to Q"), std::string::npos) << ctl.last_error();
}

TEST(SerialPortTest, NamesTheDeviceItCannotOpenAndRejectsOddBaudRates) {
  try {
    SerialPort port("/dev/tofarm-no-such-port", 9600);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/tofarm-no-such-port"), std::string::npos);
  }
  EXPECT_THROW(SerialPort("/dev/null", 12345), std::invalid_argument);
  EXPECT_THROW(SerialPort("/dev/null", 9600), std::runtime_error);  // not a terminal
}

}  // namespace
}  // namespace tofarm::control
