#include "tofarm/control/ssc32_controller.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "tofarm/control/serial_port.h"
#include "tofarm/control/ssc32_emulator.h"

namespace tofarm::control {
namespace {

TEST(Ssc32ControllerTest, SendsFirstCommandWithoutTimeThenTimedGroupMoves) {
  Ssc32Emulator emu;
  EmulatorLink link(emu);
  Ssc32Controller ctl(link);
  ctl.Move({{0, 1500}, {1, 1500}}, 1.0);
  ctl.Move({{0, 1600}, {1, 1400}, {2, 1500}}, 0.05);
  ASSERT_EQ(emu.lines().size(), 3u);
  EXPECT_EQ(emu.lines()[0], "#0P1500#1P1500");
  EXPECT_EQ(emu.lines()[1], "#2P1500");
  EXPECT_EQ(emu.lines()[2], "#0P1600#1P1400T50");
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
  Ssc32Controller ctl(port, opt);
  EXPECT_FALSE(ctl.WaitUntilDone(0.1));
  EXPECT_NE(ctl.last_error().find("no reply to Q"), std::string::npos) << ctl.last_error();
  EXPECT_FALSE(ctl.Version().has_value());
  EXPECT_FALSE(ctl.QueryPulse(3).has_value());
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
