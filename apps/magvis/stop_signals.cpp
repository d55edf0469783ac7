#include "stop_signals.hpp"

#include <CLI/CLI.hpp>
#include <time.h>

#include <csignal>
#include <cstdint>
#include <cstdio>

namespace magvis::app {

namespace {

volatile std::sig_atomic_t g_signal = 0;
// When the first signal came [ns of CLOCK_MONOTONIC].
volatile std::int64_t g_first_ns = 0;
struct sigaction g_old_int {
}, g_old_term{};

std::int64_t monotonicNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);  // async-signal-safe
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

extern "C" void onStopSignal(int sig) {
  if (g_signal == 0) {
    g_signal = sig;
    g_first_ns = monotonicNs();
    return;
  }
  // A second signal ends the process at once (its default action), unless
  // it comes within 1 s of the first: the same request delivered twice.
  // coreutils `timeout` signals its child and then its whole process group,
  // and a terminal's Ctrl-C reaches every process of the job.
  if (monotonicNs() - g_first_ns < 1000000000) return;
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
  ::raise(sig);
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
