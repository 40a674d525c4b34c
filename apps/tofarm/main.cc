// tofarm: calibrate and control a feedback-less robot arm with a time-of-flight camera.
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "apps/tofarm/cli_rules.h"
#include "apps/tofarm/command_line.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/stop_signal.h"
#include "tofarm/control/interruptible_controller.h"
#include "tofarm/common/version.h"

int main(int argc, char** argv) {
  using namespace tofarm::apps;
  SetCommandLine(argc, argv);
  CLI::App app{
      "tofarm: calibrate and control a robot arm without position feedback using a "
      "time-of-flight range camera"};
  app.set_version_flag("--version", std::string("tofarm ") + tofarm::common::kVersion);
  app.require_subcommand(1);
  int exit_code = kExitOk;
  AddInspectCommand(app, exit_code);
  AddIkCommand(app, exit_code);
  AddFkCommand(app, exit_code);
  AddSimulateCommand(app, exit_code);
  AddTargetsCommand(app, exit_code);
  AddPrecisionCommand(app, exit_code);
  AddCalibrateCommand(app, exit_code);
  AddEvaluateCommand(app, exit_code);
  AddGotoCommand(app, exit_code);
  AddMoveCommand(app, exit_code);
  AddHomeCommand(app, exit_code);
  AddSsc32EmulatorCommand(app, exit_code);
  AddBackgroundCommand(app, exit_code);
  AddFindObjectCommand(app, exit_code);
  AddPickCommand(app, exit_code);
  AddReportCommand(app, exit_code);
  ApplyOptionRules(app);
  if (const auto unknown = UnknownSubcommandMessage(app, argc, argv)) {
    std::cerr << "tofarm: " << *unknown << "\n";
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << UsageMessage(e.what()) << "\nRun with --help for more information.\n";
    return kExitUsage;
  } catch (const tofarm::control::Interrupted& e) {
    std::cerr << "tofarm: " << PrintableMessage(e.what()) << "\n";
    return kExitInterrupted;
  } catch (const std::exception& e) {
    std::string output_error;
    FlushStandardOutput(output_error);  // what was printed before the error goes out first
    std::cerr << "tofarm: error: " << PrintableMessage(e.what()) << "\n";
    return kExitError;
  }
  std::string output_error;
  if (!FlushStandardOutput(output_error)) {
    std::cerr << "tofarm: error: " << output_error << "\n";
    return kExitError;
  }
  return exit_code;
}
