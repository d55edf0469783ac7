// `magvis simulate SCENARIO.yaml -o flight.h5`: a simulated flight with every
// sensor stream, the truth, the map and the effective scenario (session/simulate_tools.hpp).
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/core/format.hpp"
#include "magvis/config/scenario_file.hpp"
#include "magvis/session/simulate_tools.hpp"
#include "stop_signals.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("simulate", msg); }

struct SimArgs {
  std::string scenario, out, magnav;
  double duration_s = -1.0;
  long long seed = -1;
  bool quiet = false;
};

// A progress bar on a terminal, a line every 10 % otherwise.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(isatty(fileno(stderr)) != 0) {}
  void operator()(double f) {
    if (quiet_) return;
    const int pct = static_cast<int>(f * 100.0 + 1e-9);
    if (tty_) {
      const int n = pct / 4;
      std::fprintf(stderr, "\r[%.*s%*s] %3d %%", n, "#########################", 25 - n, "", pct);
      if (pct >= 100) std::fprintf(stderr, "\n");
    } else if (pct >= last_ + 10) {
      std::fprintf(stderr, "simulated %d %%\n", pct);
      last_ = pct - pct % 10;
    }
  }

 private:
  bool quiet_, tty_;
  int last_ = 0;
};

void run(const SimArgs& a) {
  auto sc = config::readScenario(a.scenario);
  if (!sc) fail(sc.error().message);
  sim::Scenario s = *sc;
  if (a.duration_s >= 0.0) s.duration_s = a.duration_s;
  if (a.seed >= 0) s.seed = static_cast<std::uint64_t>(a.seed);
  auto setup = session::setUpSimulation(s, a.scenario);
  if (!setup) fail(setup.error().message);
  if (!setup->field_warning.empty())
    std::fprintf(stderr, "magvis simulate: warning: %s\n", setup->field_warning.c_str());
  Progress progress(a.quiet);
  StopSignals signals;
  auto r = session::simulateToFiles(
      *setup, {a.out, a.magnav}, [&](double f) { progress(f); }, StopSignals::predicate(), &StopSignals::name);
  if (!r) fail(r.error().message);
  std::fputs(session::text(*r).c_str(), stdout);
  if (!r->complete) {
    std::string files = r->written.flight;
    if (!r->written.magnav.empty()) files += " and " + r->written.magnav;
    interrupted(
        "simulate",
        format(
            "stopped after %.1f s of flight; wrote the flight so far to %s (valid files, the "
            "flight file with the root attribute complete = 0); %s is not written (an earlier one is left as it was)",
            r->summary.duration_s, files.c_str(), a.out.c_str()));
  }
}

}  // namespace

void addSimulate(CLI::App& app) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate a flight from a scenario: truth at the IMU rate, IMU, scalar and vector magnetometers,\n"
      "barometer and position fixes, each with its own seeded random stream. Writes one HDF5 flight file\n"
      "(every stream with its timestamps, the truth, the map, the effective scenario; docs/file-formats.md).\n"
      "The same scenario and seed give a bit-identical file. scenarios/default.yaml is the embedded default.\n"
      "Files are written as FILE.partial and renamed when complete. SIGINT/SIGTERM stop the flight: the\n"
      "files so far stay FILE.partial (valid HDF5, root attribute complete = 0), an earlier FILE is left as it\n"
      "was, exit status 3 (a second signal ends it at once).");
  cmd->add_option("SCENARIO", a->scenario, "Scenario file (.yaml)")->required();
  cmd->add_option("-o,--output", a->out, "Flight file to write (.h5)")->required();
  cmd->add_option("--magnav", a->magnav, "Also write the MagNav.jl flat layout (one row per magnetometer sample)");
  cmd->add_option("--duration", a->duration_s, "Stop after this many seconds [s] (default: the whole plan)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", a->seed, "Override the scenario's master seed")->check(CLI::NonNegativeNumber);
  cmd->add_flag("-q,--quiet", a->quiet, "No progress output");
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
