#include "tofarm/common/number_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace tofarm::common {
namespace {

TEST(NumberFormatTest, FixedDecimals) {
  EXPECT_EQ(FormatFixed(1.5, 3), "1.500");
  EXPECT_EQ(FormatFixed(-0.0004, 3), "-0.000");
  EXPECT_EQ(FormatFixed(2.25, 1, 6), "   2.2");
}

// Issue #15 (13): `fk` printed "%12.6f" into a 128-byte buffer, so a 1e300 link's x filled
// it and y and z were dropped.
TEST(NumberFormatTest, HugeNumbersAreWholeInExponentForm) {
  EXPECT_EQ(FormatFixed(1e300, 6), "1e+300");
  EXPECT_EQ(FormatFixed(-1.2345e200, 6, 12), "-1.2345e+200");
  EXPECT_EQ(FormatFixed(std::numeric_limits<double>::max(), 2), "1.7976931348623157e+308");
  EXPECT_EQ(FormatFixed(1e30, 1), "1000000000000000019884624838656.0");
}

TEST(NumberFormatTest, NonFinite) {
  EXPECT_EQ(FormatFixed(std::numeric_limits<double>::quiet_NaN(), 3), "nan");
  EXPECT_EQ(FormatFixed(-std::numeric_limits<double>::infinity(), 3), "-inf");
}

// A session's invocation keeps numbers as text: the whole text is the number, or none.
TEST(NumberFormatTest, ParseWholeNumberTakesAllOfTheTextOrNothing) {
  EXPECT_EQ(ParseWholeNumber("0.25"), 0.25);
  EXPECT_EQ(ParseWholeNumber("1e-3"), 1e-3);
  EXPECT_EQ(ParseWholeNumber("-7"), -7.0);
  EXPECT_FALSE(ParseWholeNumber(""));
  EXPECT_FALSE(ParseWholeNumber("abc"));
  EXPECT_FALSE(ParseWholeNumber("0.25 mm"));
  EXPECT_FALSE(ParseWholeNumber("1e999"));  // out of range
  const std::optional<double> nan = ParseWholeNumber("nan");
  ASSERT_TRUE(nan);
  EXPECT_TRUE(std::isnan(*nan));
}

}  // namespace
}  // namespace tofarm::common
