// Progress of long commands on standard error: one line per phase into a file or a pipe, one
// line rewritten in place on a terminal (a pseudo-terminal from script(1)), nothing with
// --quiet or --json, and never on standard output.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "apps/tofarm/test/run_tofarm.h"

namespace tofarm::apps {
namespace {

namespace fs = std::filesystem;
using testing::CommandRun;
using testing::Tofarm;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Streams {
  int exit_code = -1;
  std::string out, err;
};

Streams Split(const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("progress_command_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const CommandRun r = Tofarm("( " + std::string(TOFARM_BINARY) + " " + args + " >" + (dir / "out").string() + " 2>" +
                                  (dir / "err").string() + " )",
                              false);
  Streams s{r.exit_code, Slurp(dir / "out"), Slurp(dir / "err")};
  fs::remove_all(dir);
  return s;
}

constexpr const char* kPrecision = "precision --captures 3 --average 2";

TEST(ProgressCommandTest, NotATerminalOneLinePerPhaseOnStandardError) {
  const Streams s = Split(kPrecision);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_NE(s.err.find("precision: captures (step 1 of 3,"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("precision: done in "), std::string::npos) << s.err;
  EXPECT_EQ(s.err.find('\r'), std::string::npos);
  EXPECT_EQ(s.out.find("(step 1 of 3"), std::string::npos) << s.out;
  EXPECT_EQ(s.out.find("done in"), std::string::npos) << s.out;
}

TEST(ProgressCommandTest, QuietAndJsonPrintNoProgress) {
  const Streams quiet = Split(std::string(kPrecision) + " --quiet");
  ASSERT_EQ(quiet.exit_code, 0);
  EXPECT_EQ(quiet.err, "");
  const Streams json = Split(std::string(kPrecision) + " --json");
  ASSERT_EQ(json.exit_code, 0);
  EXPECT_EQ(json.err, "");
  EXPECT_EQ(json.out.rfind("{", 0), 0u) << json.out;
}

TEST(ProgressCommandTest, ATerminalGetsOneLineRewrittenInPlace) {
  // script(1) runs the command on a pseudo-terminal and copies what it wrote.
  const CommandRun r = Tofarm("script -qec '" + std::string(TOFARM_BINARY) + " " + kPrecision + "' /dev/null", false);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("\rprecision: captures  step 1/3  elapsed "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\rprecision: captures  step 3/3  elapsed "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\x1b[K"), std::string::npos);
  EXPECT_EQ(r.out.find("precision: done in"), std::string::npos);
}

}  // namespace
}  // namespace tofarm::apps
