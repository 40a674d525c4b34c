#pragma once
// Runs the built `tofarm` program (path in the compile definition TOFARM_BINARY) for the
// command-line tests, capturing its exit code and its output.

#include <sys/wait.h>

#include <cstdio>
#include <string>

#ifndef TOFARM_BINARY
#error "TOFARM_BINARY must name the tofarm program"
#endif

namespace tofarm::apps::testing {

struct CommandRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

/// Runs `tofarm <args>` through the shell (so `args` may quote and redirect).
inline CommandRun Tofarm(const std::string& args) {
  const std::string command = std::string(TOFARM_BINARY) + " " + args + " 2>&1";
  CommandRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return run;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) run.out.append(buf, n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

}  // namespace tofarm::apps::testing
