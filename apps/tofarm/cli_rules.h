#pragma once
/// Rules that hold for every subcommand, applied once in main so that no command can miss
/// them (README, "Exit codes and values"):
///   - a number option refuses nan and ±inf (and a value that overflows to them);
///   - every seed option (`--seed`, `--pose-seed`, ...) takes a whole number in [0, 2^53],
///     the range of a scene file's `seed`;
///   - a misspelt subcommand is named, with the nearest one suggested;
///   - a message is printed on one line with control characters escaped and its length capped;
///   - a failed write to standard output is an error (exit 1), not a silent success.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace tofarm::apps {

/// Adds the finite-number check to every floating-point option and the seed range to every
/// option whose name ends in "seed", in `app` and all its subcommands. Call after every
/// subcommand is added.
void ApplyOptionRules(CLI::App& app);

/// When argv[1] is neither an option nor one of `app`'s subcommands: the message naming it,
/// with the nearest subcommand when one is close ("did you mean 'calibrate'?").
std::optional<std::string> UnknownSubcommandMessage(const CLI::App& app, int argc,
                                                    const char* const* argv);

/// A command-line parse error's message with CLI11's range wording made readable: "Value abc
/// not in range 1 to 10000" becomes "'abc' is not a number (expected 1 to 10000)", and a bound
/// of 1.8e308 (CLI11's PositiveNumber) is not printed in 309 digits.
std::string UsageMessage(const std::string& what);

/// An exception's message made safe for the terminal: control characters escaped, at most
/// 2000 bytes.
std::string PrintableMessage(const std::string& message);

/// Flushes standard output; false (with `error` saying why) when anything written to it was
/// lost: a full disk, a closed pipe.
bool FlushStandardOutput(std::string& error);

}  // namespace tofarm::apps
