#pragma once
/// The command line as typed, for the provenance of the results files and the report.

#include <string>

namespace tofarm::apps {

/// Called once by main.
void SetCommandLine(int argc, char** argv);
/// "tofarm calibrate --results r.json ...": the arguments separated by spaces, each one that
/// holds a space, a quote or nothing in single quotes.
const std::string& CommandLine();

}  // namespace tofarm::apps
