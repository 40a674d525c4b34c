#pragma once
// Runs the built `tofarm` program (path in the compile definition TOFARM_BINARY) for the
// command-line tests, capturing its exit code and its output.

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#ifndef TOFARM_BINARY
#error "TOFARM_BINARY must name the tofarm program"
#endif

namespace tofarm::apps::testing {

/// Writes `text` with its first `from` replaced by `to` into `file` (a session's manifest edited
/// by hand); false, with nothing written, when `text` holds no `from`.
inline bool WriteReplacing(const std::string& file, std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at == std::string::npos) return false;
  text.replace(at, from.size(), to);
  std::ofstream(file) << text;
  return true;
}

struct CommandRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

/// Runs `tofarm <args>` through the shell (so `args` may quote and redirect). With
/// `prefix_binary` false, `args` is the whole command line (to set variables before it).
inline CommandRun Tofarm(const std::string& args, bool prefix_binary = true) {
  const std::string command = (prefix_binary ? std::string(TOFARM_BINARY) + " " : std::string()) + args + " 2>&1";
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

/// Starts `tofarm <args>` in the background with stdout and stderr going to `out_file`;
/// returns its process id (-1 when it cannot start). Stop it with kill() and FinishTofarm().
inline pid_t SpawnTofarm(const std::vector<std::string>& args, const std::string& out_file) {
  // Everything is built before fork: the test may run threads (an emulator), so the child
  // only makes async-signal-safe calls.
  std::string binary = TOFARM_BINARY;
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  argv.push_back(binary.data());
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int fd = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
  }
  ::execv(binary.c_str(), argv.data());
  ::_exit(127);
}

/// Waits for a process SpawnTofarm started; its exit code, or -1 when a signal ended it.
inline int FinishTofarm(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace tofarm::apps::testing
