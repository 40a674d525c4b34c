#pragma once
/// Subcommands of the `tofarm` program. Each Add*Command registers one subcommand on
/// `app`; when it runs, it stores its exit status in `exit_code`
/// (kExitOk, kExitError for bad input or a failure, kExitNoAnswer when a valid request
/// has no answer: an unreachable IK target, a refused calibration). Exceptions escape to
/// main, which prints them on one line and exits with kExitError.

#include <CLI/CLI.hpp>

namespace tofarm::apps {

inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitNoAnswer = 3;

void AddInspectCommand(CLI::App& app, int& exit_code);
void AddIkCommand(CLI::App& app, int& exit_code);
void AddFkCommand(CLI::App& app, int& exit_code);
void AddSimulateCommand(CLI::App& app, int& exit_code);
void AddTargetsCommand(CLI::App& app, int& exit_code);
void AddPrecisionCommand(CLI::App& app, int& exit_code);
void AddCalibrateCommand(CLI::App& app, int& exit_code);
void AddEvaluateCommand(CLI::App& app, int& exit_code);
void AddGotoCommand(CLI::App& app, int& exit_code);
void AddMoveCommand(CLI::App& app, int& exit_code);
void AddHomeCommand(CLI::App& app, int& exit_code);
void AddSsc32EmulatorCommand(CLI::App& app, int& exit_code);
void AddBackgroundCommand(CLI::App& app, int& exit_code);
void AddFindObjectCommand(CLI::App& app, int& exit_code);
void AddPickCommand(CLI::App& app, int& exit_code);
void AddReportCommand(CLI::App& app, int& exit_code);

}  // namespace tofarm::apps
