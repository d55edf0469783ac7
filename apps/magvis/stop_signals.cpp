#include "stop_signals.hpp"

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>

namespace magvis::app {

namespace {

volatile std::sig_atomic_t g_signal = 0;
struct sigaction g_old_int {
}, g_old_term{};

extern "C" void onStopSignal(int sig) {
  if (g_signal == 0) g_signal = sig;
  // A second signal takes the default action: the process ends at once.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(SIGINT, &dfl, nullptr);
  ::sigaction(SIGTERM, &dfl, nullptr);
}

}  // namespace

StopSignals::StopSignals(bool restart) {
  g_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sa.sa_flags = restart ? SA_RESTART : 0;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, &g_old_int);
  ::sigaction(SIGTERM, &sa, &g_old_term);
}

StopSignals::~StopSignals() {
  ::sigaction(SIGINT, &g_old_int, nullptr);
  ::sigaction(SIGTERM, &g_old_term, nullptr);
}

bool StopSignals::requested() { return g_signal != 0; }

std::string StopSignals::name() {
  switch (g_signal) {
    case 0: return "";
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "signal " + std::to_string(static_cast<int>(g_signal));
  }
}

void interrupted(const std::string& command, const std::string& what) {
  const std::string by = StopSignals::name();
  std::fflush(stdout);
  std::fprintf(stderr, "magvis %s: interrupted%s%s: %s\n", command.c_str(), by.empty() ? "" : " by ", by.c_str(),
               what.c_str());
  throw CLI::RuntimeError(kExitIncomplete);
}

}  // namespace magvis::app
