#include "tofarm/control/ssc32_protocol.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace tofarm::control::ssc32 {
namespace {

TEST(Ssc32ProtocolTest, FormatsGroupMovesAsTheUserGuide) {
  EXPECT_EQ(FormatGroupMove({{5, 1600}, {10, 750}}, 2500), "#5P1600#10P750T2500\r");
  EXPECT_EQ(FormatGroupMove({{0, 1500.4}}, std::nullopt), "#0P1500\r");
  EXPECT_EQ(FormatGroupMove({{0, 1500.6}}, 0), "#0P1501T0\r");
  EXPECT_EQ(FormatQueryPulse(31), "QP31\r");
  EXPECT_EQ(DecodeQueryPulse(150), 1500);
}

TEST(Ssc32ProtocolTest, RejectsValuesTheBoardCannotTakeNamingTheChannel) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { FormatGroupMove({{32, 1500}}, 100); }).find("channel 32"), std::string::npos);
  EXPECT_NE(message([] { FormatGroupMove({{3, 2600}}, 100); }).find("channel 3 pulse 2600"),
            std::string::npos);
  EXPECT_NE(message([] { FormatGroupMove({{3, 499}}, 100); }).find("499"), std::string::npos);
  EXPECT_NE(message([] { FormatGroupMove({{3, 1500}}, 70000); }).find("70000 ms"), std::string::npos);
  EXPECT_NE(message([] { FormatGroupMove({}, 10); }).find("no channels"), std::string::npos);
  EXPECT_THROW(FormatQueryPulse(-1), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::control::ssc32
