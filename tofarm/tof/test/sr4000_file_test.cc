#include "tofarm/tof/sr4000_file.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tofarm/common/file_io.h"

namespace tofarm::tof {
namespace {

namespace fs = std::filesystem;

fs::path SharedData() {
  const char* env = std::getenv("TOFARM_SHARED_DIR");
  return fs::path(env != nullptr ? env : "../shared") / "data" / "sr4000";
}

/// Splits the file's text into lines and tab-separated tokens (independent of the reader).
std::vector<std::vector<std::string>> Tokens(const std::string& text) {
  std::vector<std::vector<std::string>> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> toks;
    std::istringstream ls(line);
    std::string t;
    while (std::getline(ls, t, '\t')) toks.push_back(t);
    lines.push_back(toks);
  }
  return lines;
}

TEST(Sr4000FileTest, RealFrameHoldsTheFilesValuesInFrameC) {
  const fs::path file = SharedData() / "Y1" / "frm_0002.dat";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is absent";
  const Frame f = ReadSr4000File(file);
  ASSERT_EQ(f.width, 176);
  ASSERT_EQ(f.height, 144);
  const auto lines = Tokens(common::ReadFile(file));
  ASSERT_EQ(lines[0][0], "% Calibrated Distance");
  ASSERT_EQ(lines[145][0], "% Calibrated xVector");
  ASSERT_EQ(lines[290][0], "% Calibrated yVector");
  ASSERT_EQ(lines[435][0], "% Amplitude");
  ASSERT_EQ(lines[580][0], "% Confidence map");
  // Block b's row v is line 145·b + 1 + v.
  auto value = [&](int block, int v, int u) {
    return std::stof(
        lines[static_cast<std::size_t>(145 * block + 1 + v)][static_cast<std::size_t>(u)]);
  };
  int checked = 0;
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{
           {0, 0}, {175, 0}, {0, 143}, {175, 143}, {88, 72}, {17, 101}, {140, 33}}) {
    const int i = v * 176 + u;
    const float z = value(0, v, u), x = -value(1, v, u), y = -value(2, v, u);
    EXPECT_EQ(f.amplitude[i], value(3, v, u));
    EXPECT_EQ(f.confidence[i], value(4, v, u));
    EXPECT_TRUE(std::isnan(f.offset[i]));
    if (z > 0) {
      EXPECT_TRUE(f.valid(i));
      EXPECT_EQ(f.x[i], x) << u << "," << v;
      EXPECT_EQ(f.y[i], y) << u << "," << v;
      EXPECT_EQ(f.z[i], z) << u << "," << v;
      EXPECT_FLOAT_EQ(f.distance[i], std::sqrt(x * x + y * y + z * z));
      ++checked;
    }
  }
  EXPECT_GE(checked, 5);
  // The axis conversion: x_C grows to the right (column 175), y_C downwards (row 143).
  const int left = 72 * 176 + 5, right = 72 * 176 + 170, top = 5 * 176 + 88,
            bottom = 138 * 176 + 88;
  EXPECT_LT(f.x[left] / f.z[left], -0.3f);
  EXPECT_GT(f.x[right] / f.z[right], 0.3f);
  EXPECT_LT(f.y[top] / f.z[top], -0.2f);
  EXPECT_GT(f.y[bottom] / f.z[bottom], 0.2f);
  EXPECT_DOUBLE_EQ(f.timestamp_s, 0.032);
  // Pixels with z <= 0 in the file are invalid.
  int invalid = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    const float z = value(0, i / 176, i % 176);
    EXPECT_EQ(f.valid(i), z > 0) << i;
    if (!f.valid(i)) {
      ++invalid;
      EXPECT_TRUE(std::isnan(f.distance[i]) && std::isnan(f.x[i]) && std::isnan(f.z[i]));
    }
  }
  EXPECT_EQ(invalid, 3);  // frm_0002 of Y1 has three pixels with z = 0
}

TEST(Sr4000FileTest, FirstAndLastFrameOfEverySceneParse) {
  if (!fs::exists(SharedData())) GTEST_SKIP() << SharedData() << " is absent";
  int files = 0;
  for (const char* scene : {"Y1", "Y2", "Y3", "Y4"}) {
    for (int k : {1, 4}) {
      const fs::path file = SharedData() / scene / ("frm_000" + std::to_string(k) + ".dat");
      const Frame f = ReadSr4000File(file);
      int valid = 0;
      for (int i = 0; i < f.pixel_count(); ++i) valid += f.valid(i);
      EXPECT_GT(valid, 25000) << file;
      ++files;
    }
  }
  EXPECT_EQ(files, 8);
}

/// A synthetic, well-formed frame text: z = 1 + i/25344, x_file = 0.5·z, y_file = −0.25·z.
std::string SyntheticText() {
  std::string s;
  const char* headers[5] = {"% Calibrated Distance", "% Calibrated xVector", "% Calibrated yVector",
                            "% Amplitude", "% Confidence map"};
  char buf[32];
  for (int b = 0; b < 5; ++b) {
    s += headers[b];
    s += '\n';
    for (int v = 0; v < 144; ++v) {
      for (int u = 0; u < 176; ++u) {
        const int i = v * 176 + u;
        const double z = 1.0 + i / 25344.0;
        const double val = b == 0   ? z
                           : b == 1 ? 0.5 * z
                           : b == 2 ? -0.25 * z
                           : b == 3 ? i % 3000
                                    : i % 8;
        std::snprintf(buf, sizeof buf, b < 3 ? "%.4f" : "%.0f", val);
        if (u) s += '\t';
        s += buf;
      }
      s += '\n';
    }
  }
  s += "% additional data / time stamp [ms]\n125";
  for (int u = 1; u < 176; ++u) s += "\tnan";
  s += '\n';
  return s;
}

class MalformedTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tofarm_sr4000_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    static const std::string text = SyntheticText();
    text_ = text;
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Writes `text` to a file and returns the reader's error message ("" when it parsed).
  std::string ErrorFor(const std::string& text, const std::string& name = "bad.dat") {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    try {
      ReadSr4000File(p);
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      return msg;
    }
    return "";
  }
  /// The offset of the start of line `n` (0-based).
  std::size_t LineStart(int n) const {
    std::size_t pos = 0;
    for (int k = 0; k < n; ++k) pos = text_.find('\n', pos) + 1;
    return pos;
  }

  fs::path dir_;
  std::string text_;
};

TEST_F(MalformedTest, SyntheticTextParses) {
  EXPECT_EQ(ErrorFor(text_), "");
  const Frame f = ParseSr4000Text(text_, "synthetic");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", 0.5 * (1.0 + 100 / 25344.0));
  EXPECT_EQ(f.x[100], -std::stof(buf));
  std::snprintf(buf, sizeof buf, "%.4f", -0.25 * (1.0 + 100 / 25344.0));
  EXPECT_EQ(f.y[100], -std::stof(buf));
  EXPECT_EQ(f.amplitude[2999], 2999.0f);
  EXPECT_EQ(f.confidence[9], 1.0f);
  EXPECT_DOUBLE_EQ(f.timestamp_s, 0.125);
}

TEST_F(MalformedTest, MissingFile) {
  try {
    ReadSr4000File(dir_ / "absent.dat");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.dat: no such file"), std::string::npos);
  }
}

TEST_F(MalformedTest, EmptyFile) { EXPECT_NE(ErrorFor("").find("empty file"), std::string::npos); }

TEST_F(MalformedTest, TruncatedInsideARow) {
  const std::string msg = ErrorFor(text_.substr(0, LineStart(300) + 100));
  EXPECT_NE(msg.find("truncated: block '% Calibrated yVector' row 10"), std::string::npos) << msg;
}

TEST_F(MalformedTest, TruncatedAtALineEnd) {
  const std::string msg = ErrorFor(text_.substr(0, LineStart(200)));
  EXPECT_NE(msg.find("truncated: block '% Calibrated xVector' ends after 54 of 144 rows"),
            std::string::npos)
      << msg;
}

TEST_F(MalformedTest, BlockWithTooFewRows) {
  std::string t = text_;
  t.erase(LineStart(440), LineStart(441) - LineStart(440));  // a row of the Amplitude block
  const std::string msg = ErrorFor(t);
  EXPECT_NE(msg.find("block '% Amplitude' has 143 rows, expected 144"), std::string::npos) << msg;
}

TEST_F(MalformedTest, BlockWithTooManyRows) {
  std::string t = text_;
  t.insert(LineStart(10), t.substr(LineStart(10), LineStart(11) - LineStart(10)));
  const std::string msg = ErrorFor(t);
  EXPECT_NE(msg.find("block '% Calibrated Distance' has more than 144 rows"), std::string::npos)
      << msg;
}

TEST_F(MalformedTest, RowWithTooFewColumns) {
  std::string t = text_;
  const std::size_t end = t.find('\n', LineStart(600));
  const std::size_t last_tab = t.rfind('\t', end);
  t.erase(last_tab, end - last_tab);
  const std::string msg = ErrorFor(t);
  EXPECT_NE(msg.find("block '% Confidence map' row 20: 175 values, expected 176"),
            std::string::npos)
      << msg;
}

TEST_F(MalformedTest, RowWithTooManyColumns) {
  std::string t = text_;
  t.insert(t.find('\n', LineStart(3)), "\t1.0");
  const std::string msg = ErrorFor(t);
  EXPECT_NE(msg.find("block '% Calibrated Distance' row 3: more than 176 values"),
            std::string::npos)
      << msg;
}

TEST_F(MalformedTest, NonNumericToken) {
  std::string t = text_;
  std::size_t pos = LineStart(150);                         // block xVector, row 5
  for (int k = 0; k < 6; ++k) pos = t.find('\t', pos) + 1;  // column 7
  t.replace(pos, t.find('\t', pos) - pos, "0.4x1");
  const std::string msg = ErrorFor(t);
  EXPECT_NE(msg.find("block '% Calibrated xVector' row 5 column 7: not a number: '0.4x1'"),
            std::string::npos)
      << msg;
}

// Issue #15 (minor): the bytes of a bad token or header went into the message whole and raw.
TEST_F(MalformedTest, QuotedInputIsCappedAndEscaped) {
  std::string t = text_;
  t.replace(LineStart(435), 11, "% \x1b[31m" + std::string(700000, '\r') + "x");
  const std::string header = ErrorFor(t);
  EXPECT_LT(header.size(), 300u) << header.substr(0, 300);
  EXPECT_NE(header.find("unknown block header '% \\x1B[31m\\r\\r"), std::string::npos) << header;
  EXPECT_EQ(header.find('\x1b'), std::string::npos);
  std::string token = text_;
  const std::size_t pos = LineStart(150);
  token.replace(pos, token.find('\t', pos) - pos, std::string(700000, 'x'));
  const std::string msg = ErrorFor(token);
  EXPECT_LT(msg.size(), 300u) << msg.substr(0, 300);
  EXPECT_NE(msg.find("more bytes)"), std::string::npos) << msg;
}

// Issue #15 (7): 1e-50 became +inf. A number too small for a float is read as the float
// nearest to it (a subnormal, or zero), a number too large as infinity.
TEST_F(MalformedTest, TinyValuesAreTheNumbersTheyAre) {
  std::string t = text_;
  std::size_t pos = LineStart(435 + 1);  // the amplitude block's first row
  const std::vector<std::string> values = {"1e-50", "-1e-50", "1e-40", "1e-400", "-1e-400",
                                           "1e50", "-1e400", "1.5e-45"};
  for (const auto& v : values) {
    const std::size_t end = t.find('\t', pos);
    t.replace(pos, end - pos, v);
    pos += v.size() + 1;
  }
  const Frame f = ParseSr4000Text(t, "tiny");
  EXPECT_EQ(f.amplitude[0], 0.0f);
  EXPECT_FALSE(std::signbit(f.amplitude[0]));
  EXPECT_EQ(f.amplitude[1], 0.0f);
  EXPECT_TRUE(std::signbit(f.amplitude[1]));
  EXPECT_FLOAT_EQ(f.amplitude[2], 1e-40f);  // a subnormal float
  EXPECT_GT(f.amplitude[2], 0.0f);
  EXPECT_EQ(f.amplitude[3], 0.0f);
  EXPECT_EQ(f.amplitude[4], 0.0f);
  EXPECT_TRUE(std::signbit(f.amplitude[4]));
  EXPECT_EQ(f.amplitude[5], std::numeric_limits<float>::infinity());
  EXPECT_EQ(f.amplitude[6], -std::numeric_limits<float>::infinity());
  EXPECT_EQ(f.amplitude[7], std::numeric_limits<float>::denorm_min());
}

TEST_F(MalformedTest, MissingBlock) {
  std::string t = text_;
  t.erase(LineStart(580), LineStart(725) - LineStart(580));  // the confidence map
  const std::string msg = ErrorFor(t);
  EXPECT_NE(msg.find("missing block '% Confidence map'"), std::string::npos) << msg;
}

TEST_F(MalformedTest, UnknownAndRepeatedHeaders) {
  std::string t = text_;
  t.replace(LineStart(435), 11, "% Intensity");
  EXPECT_NE(ErrorFor(t).find("unknown block header '% Intensity'"), std::string::npos);
  std::string twice = text_;
  twice += twice.substr(LineStart(580), LineStart(725) - LineStart(580));
  EXPECT_NE(ErrorFor(twice).find("block '% Confidence map' appears twice"), std::string::npos);
  EXPECT_NE(ErrorFor("hello\n").find("line 1: expected a block header"), std::string::npos);
}

TEST_F(MalformedTest, RealFileEditedInMemory) {
  const fs::path file = SharedData() / "Y3" / "frm_0001.dat";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is absent";
  std::string t = common::ReadFile(file);
  EXPECT_NE(ErrorFor(t.substr(0, t.size() / 2)).find("truncated"), std::string::npos);
  t.replace(t.find("% Amplitude\n") + 12, 1, "#");
  EXPECT_NE(ErrorFor(t).find("block '% Amplitude' row 1 column 1: not a number"),
            std::string::npos);
}

}  // namespace
}  // namespace tofarm::tof
