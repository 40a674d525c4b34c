#include "apps/tofarm/cli_rules.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <vector>

#include "tofarm/common/quote.h"

namespace tofarm::apps {
namespace {

/// The largest seed: 2^53, as for a scene file's `seed` (every seed up to it is exact in a
/// double, the type YAML numbers are read as).
constexpr long long kMaxSeed = 9007199254740992LL;

const CLI::Validator& FiniteNumber() {
  static const CLI::Validator check(
      [](std::string& value) -> std::string {
        errno = 0;
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end == value.c_str()) return {};  // not a number at all: the option's own parse says so
        if (!std::isfinite(v) || (errno == ERANGE && std::fabs(v) > 1)) {
          return "'" + value + "' is not a finite number";
        }
        return {};
      },
      "FINITE", "FINITE");
  return check;
}

const CLI::Validator& SeedRange() {
  static const CLI::Validator check(
      [](std::string& value) -> std::string {
        const bool digits = !value.empty() && value.size() <= 20 &&
                            std::all_of(value.begin(), value.end(),
                                        [](char c) { return c >= '0' && c <= '9'; });
        if (!digits || std::strtoull(value.c_str(), nullptr, 10) > static_cast<unsigned long long>(kMaxSeed)) {
          return "'" + value + "' is not a seed: expected a whole number from 0 to 2^53 (" +
                 std::to_string(kMaxSeed) + ")";
        }
        return {};
      },
      "SEED", "SEED");
  return check;
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

void ApplyOptionRules(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_name().find("FLOAT") != std::string::npos) option->check(FiniteNumber());
    if (EndsWith(option->get_name(), "seed")) option->check(SeedRange());
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) ApplyOptionRules(*sub);
}

std::optional<std::string> UnknownSubcommandMessage(const CLI::App& app, int argc,
                                                    const char* const* argv) {
  if (argc < 2 || argv[1][0] == '-') return std::nullopt;
  const std::string given = argv[1];
  std::string nearest;
  std::size_t best = std::string::npos;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->get_name() == given) return std::nullopt;
    const std::size_t d = EditDistance(given, sub->get_name());
    if (d < best) {
      best = d;
      nearest = sub->get_name();
    }
  }
  std::string message = "unknown subcommand " + common::Quote(given);
  // Close enough to be a slip: at most a third of the name's letters wrong (at least 2).
  if (best <= std::max<std::size_t>(2, nearest.size() / 3)) {
    message += "; did you mean '" + nearest + "'?";
  }
  return message + " (tofarm --help lists the subcommands)";
}

std::string UsageMessage(const std::string& what) {
  const std::string value_tag = "Value ", range_tag = " not in range ", to_tag = " to ";
  const std::size_t v = what.find(value_tag), r = what.find(range_tag);
  if (v == std::string::npos || r == std::string::npos || r < v) return PrintableMessage(what);
  const std::size_t t = what.find(to_tag, r + range_tag.size());
  if (t == std::string::npos) return PrintableMessage(what);
  const std::string value = what.substr(v + value_tag.size(), r - v - value_tag.size());
  const double lo = std::strtod(what.c_str() + r + range_tag.size(), nullptr);
  const double hi = std::strtod(what.c_str() + t + to_tag.size(), nullptr);
  const auto bound = [](double b) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", b);
    return std::string(buf);
  };
  char* end = nullptr;
  const double given = std::strtod(value.c_str(), &end);
  const bool number = !value.empty() && end == value.c_str() + value.size();
  // CLI11's PositiveNumber is [DBL_MIN, DBL_MAX] and NonNegativeNumber [0, DBL_MAX]; both
  // print their minimum as 0.000000. A 0 refused can only be PositiveNumber's.
  const std::string expected =
      hi >= 1e308 ? (lo == 0 && number && given == 0 ? std::string("a number above 0")
                                                      : "at least " + bound(lo))
                  : bound(lo) + " to " + bound(hi);
  return what.substr(0, v) + common::Quote(value) +
         (number ? " is outside the allowed values (expected " : " is not a number (expected ") +
         expected + ")";
}

std::string PrintableMessage(const std::string& message) {
  return common::EscapeForMessage(message, 2000);
}

bool FlushStandardOutput(std::string& error) {
  errno = 0;
  std::cout.flush();  // with sync_with_stdio, this is stdout's own fflush: errno says why
  const bool flushed = std::fflush(stdout) == 0;
  if (flushed && !std::cout.fail() && !std::ferror(stdout)) return true;
  error = std::string("cannot write to standard output") +
          (errno != 0 ? std::string(" (") + std::strerror(errno) + ")" : std::string());
  return false;
}

}  // namespace tofarm::apps
