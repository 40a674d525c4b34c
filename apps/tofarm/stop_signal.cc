#include "apps/tofarm/stop_signal.h"

#include <signal.h>

namespace tofarm::apps {
namespace {

std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "a signal handler may only touch lock-free atomics");

extern "C" void RaiseStopRequest(int /*signal*/) { g_stop_requested.store(true); }

}  // namespace

const std::atomic<bool>& InstallStopOnSignal() {
  static const bool installed = [] {
    struct sigaction action {};
    action.sa_handler = RaiseStopRequest;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;  // the second signal takes the default action
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    return true;
  }();
  (void)installed;
  return g_stop_requested;
}

}  // namespace tofarm::apps
