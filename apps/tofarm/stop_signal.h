#pragma once
/// Ctrl-C on real hardware: SIGINT and SIGTERM raise a stop request that the board's
/// controller watches (control::InterruptibleController, under the joint commander), so the arm
/// is stopped where it is (the SSC-32's STOP) instead of the program dying with a move running. The handler only stores to a
/// lock-free atomic; the serial traffic happens on the main thread. A second signal ends the
/// program at once (the default action is restored by the first).

#include <atomic>

namespace tofarm::apps {

/// Installs the handlers (once; later calls do nothing) and returns the flag they raise.
const std::atomic<bool>& InstallStopOnSignal();

/// The exit status after an interruption (128 + SIGINT, as shells report it).
inline constexpr int kExitInterrupted = 130;

}  // namespace tofarm::apps
