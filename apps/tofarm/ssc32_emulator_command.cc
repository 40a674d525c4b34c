// tofarm ssc32-emulator: serves the SSC-32 emulator on a pseudo-terminal so the live commands
// (`--port`) and any other SSC-32 client can be tried without a board.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>

#include "apps/tofarm/commands.h"
#include "apps/tofarm/stop_signal.h"
#include "tofarm/common/json.h"
#include "tofarm/control/ssc32_emulator.h"

namespace tofarm::apps {
namespace {

namespace fs = std::filesystem;

struct EmulatorFlags {
  std::string link;
  bool json = false;
};

// Makes `link` a symbolic link to `device`, replacing an earlier link (never a file).
void MakeLink(const std::string& device, const fs::path& link) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(link, ec);
  if (fs::exists(st) && !fs::is_symlink(st)) {
    throw std::runtime_error("ssc32-emulator: --link " + link.string() +
                             " exists and is not a symbolic link; not replacing it");
  }
  const fs::path tmp = link.string() + ".tmp" + std::to_string(::getpid());
  fs::remove(tmp, ec);
  fs::create_symlink(device, tmp, ec);
  if (ec) {
    throw std::runtime_error("ssc32-emulator: --link " + link.string() + ": cannot create the link (" +
                             ec.message() + ")");
  }
  fs::rename(tmp, link, ec);  // atomic: a client never sees a half-made link
  if (ec) {
    fs::remove(tmp);
    throw std::runtime_error("ssc32-emulator: --link " + link.string() + ": " + ec.message());
  }
}

void Serve(const EmulatorFlags& flags) {
  const std::atomic<bool>& stop = InstallStopOnSignal();
  control::PtyEmulator pty;
  if (!flags.link.empty()) MakeLink(pty.device(), flags.link);
  if (flags.json) {
    common::Json out = common::Json::MakeObject();
    out.Set("device", pty.device()).Set("link", flags.link.empty() ? common::Json() : common::Json(flags.link));
    std::cout << out.Dump(2) << std::endl;
  } else {
    std::cout << "SSC-32 emulator on " << pty.device();
    if (!flags.link.empty()) std::cout << " (link " << flags.link << ")";
    std::cout << "; try: tofarm home --port " << (flags.link.empty() ? pty.device() : flags.link)
              << "\nCtrl-C to stop" << std::endl;
  }
  while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (!flags.link.empty()) {
    // Remove the link only if it still points at this emulator.
    std::error_code ec;
    if (fs::is_symlink(fs::symlink_status(flags.link, ec)) && fs::read_symlink(flags.link, ec) == pty.device()) {
      fs::remove(flags.link, ec);
    }
  }
  if (!flags.json) std::cout << "SSC-32 emulator stopped" << std::endl;
}

}  // namespace

void AddSsc32EmulatorCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<EmulatorFlags>();
  CLI::App* sub = app.add_subcommand(
      "ssc32-emulator",
      "Serve the SSC-32 emulator on a pseudo-terminal (docs/control.md) until SIGINT/SIGTERM; "
      "prints the device to give to --port");
  sub->add_option("--link", flags->link, "Also make PATH a symbolic link to the device (removed on exit)");
  sub->add_flag("--json", flags->json, "Print the device as JSON");
  sub->callback([flags, &exit_code] {
    Serve(*flags);
    exit_code = kExitOk;
  });
}

}  // namespace tofarm::apps
