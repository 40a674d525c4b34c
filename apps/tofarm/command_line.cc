#include "apps/tofarm/command_line.h"

#include <filesystem>

namespace tofarm::apps {
namespace {
std::string& Stored() {
  static std::string text;
  return text;
}
}  // namespace

void SetCommandLine(int argc, char** argv) {
  std::string& out = Stored();
  out.clear();
  for (int i = 0; i < argc; ++i) {
    std::string a = i == 0 ? std::filesystem::path(argv[0]).filename().string() : std::string(argv[i]);
    if (!out.empty()) out += ' ';
    if (a.empty() || a.find_first_of(" \t'\"\\$") != std::string::npos) {
      std::string q = "'";
      for (const char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      a = q + "'";
    }
    out += a;
  }
}

const std::string& CommandLine() { return Stored(); }

}  // namespace tofarm::apps
