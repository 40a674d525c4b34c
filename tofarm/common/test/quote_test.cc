#include "tofarm/common/quote.h"

#include <gtest/gtest.h>

#include <string>

namespace tofarm::common {
namespace {

TEST(QuoteTest, ControlCharactersAreEscaped) {
  EXPECT_EQ(Quote("a\x1b[2Jb\r\n\t\\"), "'a\\x1B[2Jb\\r\\n\\t\\\\'");
  EXPECT_EQ(Quote(std::string("\0\x7f", 2)), "'\\x00\\x7F'");
  // U+009B (CSI in the C1 range) written in UTF-8; µ (U+00B5) stays as it is.
  EXPECT_EQ(Quote("\xC2\x9B" "1m µs"), "'\\xC2\\x9B1m µs'");
}

TEST(QuoteTest, LongTextIsCutWithTheCountOfWhatWasLeftOut) {
  // Issue #15 (minor): a .dat made of 710 KB of CR bytes gave a 710 KB error line.
  const std::string crs(710000, '\r');
  const std::string quoted = Quote(crs, 8);
  EXPECT_EQ(quoted, "'\\r\\r\\r\\r\\r\\r\\r\\r… (709992 more bytes)'");
  EXPECT_EQ(Quote("abc", 3), "'abc'");
}

TEST(QuoteTest, CutNeverSplitsAUtf8Sequence) {
  // "µ" is two bytes: a cut after 2 bytes of "aµ" would keep half of it.
  EXPECT_EQ(EscapeForMessage("aµb", 2), "a… (3 more bytes)");
  EXPECT_EQ(EscapeForMessage("aµb", 3), "aµ… (1 more byte)");
}

}  // namespace
}  // namespace tofarm::common
