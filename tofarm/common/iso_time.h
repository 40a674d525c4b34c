#pragma once
/// The current time as ISO 8601 UTC, e.g. "2026-12-16T05:24:00Z", for the `created` keys of
/// the files tofarm writes (informational).

#include <ctime>
#include <string>

namespace tofarm::common {

inline std::string NowIso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace tofarm::common
