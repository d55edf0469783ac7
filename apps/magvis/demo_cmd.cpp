// `magvis demo`: the embedded default scenario flown and navigated three ways
// (session::runScenario), or a Monte Carlo over seeds (session::monteCarlo).
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "magvis/core/format.hpp"
#include "magvis/config/run_config.hpp"
#include "magvis/config/scenario_file.hpp"
#include "magvis/eval/report.hpp"
#include "magvis/session/run_scenario.hpp"
#include "magvis/session/summary.hpp"
#include "stop_signals.hpp"
#include "subcommands.hpp"

namespace magvis::app {

extern const char* const kDefaultScenarioYaml;  // generated from scenarios/default.yaml

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("demo", msg); }

struct DemoArgs {
  std::string out = "magvis-demo";
  std::string scenario;  // empty: the embedded default
  long long seed = -1;
  double duration_s = -1.0;
  double imu_rate_Hz = 100.0;
  int runs = 1;
  bool no_report = false;
  double mag_noise_nT = -1.0;  // < 0: the navigator's default
  std::string fixes = "auto";  // auto | vision | stand-in
  double latency_s = -1.0;     // < 0: the scenario's camera.latency_s
  std::string vision_config;   // a run configuration: its vision: section
};

void run(const DemoArgs& a) {
  auto sc = a.scenario.empty() ? config::parseScenario(kDefaultScenarioYaml, "scenarios/default.yaml (embedded)")
                               : config::readScenario(a.scenario);
  if (!sc) fail(sc.error().message);
  sim::Scenario s = *sc;
  if (a.seed >= 0) s.seed = static_cast<std::uint64_t>(a.seed);
  if (a.duration_s >= 0.0) s.duration_s = a.duration_s;
  s.trajectory.rate_Hz = a.imu_rate_Hz;
  s.truth_rate_Hz = std::min(s.truth_rate_Hz, a.imu_rate_Hz);

  ::mkdir(a.out.c_str(), 0755);
  session::ScenarioRunOptions o;
  o.out = a.out;
  o.mag_noise_nT = a.mag_noise_nT;
  o.fixes = a.fixes == "vision"     ? session::Fixes::kVision
            : a.fixes == "stand-in" ? session::Fixes::kStandIn
                                    : session::Fixes::kAuto;
  o.vision_latency_s = a.latency_s;
  if (!a.vision_config.empty()) {
    auto rc = config::readRunConfig(a.vision_config);
    if (!rc) fail(rc.error().message);
    o.vision = rc->vision;
  }
  o.warning = [](const std::string& w) { std::fprintf(stderr, "magvis demo: warning: %s\n", w.c_str()); };
  if (a.runs == 1) o.progress = progressLine("demo");
  StopSignals signals;
  o.stop = StopSignals::predicate();
  bool first = true;
  auto mc = session::monteCarlo(s, o, a.runs, [&](const session::RunResult& run) {
    session::RunResult r = run;
    if (!r.complete) r.interrupted = StopSignals::name();
    if (first) {
      std::fputs(session::scenarioText(r).c_str(), stdout);
      if (auto w = writeJson(a.out + "/summary.json", session::summaryJson(r)); !w) fail(w.error().message);
      first = false;
    } else {
      std::printf("seed %llu:", static_cast<unsigned long long>(r.seed));
      for (const session::LaneResult& l : r.lanes)
        std::printf(" %s DRMS %.1f m;", l.name.c_str(), l.eval.errors.drms());
      std::printf(" NEES %s %.2f\n", r.lanes[1].name.c_str(), r.lanes[1].eval.nees.mean());
    }
    std::fflush(stdout);
  });
  if (!mc) fail(mc.error().message);
  if (!mc->complete) mc->interrupted = StopSignals::name();
  if (a.runs > 1) {
    std::printf("\n%s", session::monteCarloText(*mc).c_str());
    if (auto w = writeJson(a.out + "/montecarlo.json", session::monteCarloJson(*mc)); !w) fail(w.error().message);
  }
  if (!mc->complete) {
    const session::RunResult& r0 = mc->runs.front();
    std::string where = format("stopped after %.1f s of flight", r0.duration_s);
    if (a.runs > 1) {
      const std::size_t finished = r0.complete ? mc->runs.size() : 0;
      where = format("stopped in run %zu of %d; montecarlo.json (\"complete\": false) holds the %zu finished",
                     finished + 1, a.runs, finished);
    }
    interrupted("demo",
                format("%s; %s/ and %s/mag_only/ hold what the first run computed (summary.json with "
                       "\"complete\": %s); no plots drawn (`magvis report %s` draws them)",
                       where.c_str(), a.out.c_str(), a.out.c_str(), r0.complete ? "true" : "false", a.out.c_str()));
  }
  if (!a.no_report) {
    for (const std::string& dir : {a.out, a.out + "/mag_only"}) {
      auto r = eval::writeReport(dir);
      if (!r) {
        std::fprintf(stderr, "magvis demo: report not drawn: %s\n", r.error().message.c_str());
        break;
      }
      std::printf("plots in %s/: track.png, error_ne.png, innovations.png, track.kml\n", dir.c_str());
      for (const std::string& n : r->notes) std::printf("  note: %s\n", n.c_str());
    }
  }
  std::printf("wrote %s/summary.json%s; solutions, errors and innovations of the %s lane in %s/ and of\n"
              "the mag-only lane in %s/mag_only/\n",
              a.out.c_str(), a.runs > 1 ? (" and " + a.out + "/montecarlo.json").c_str() : "",
              mc->runs.front().lanes.front().name.c_str(), a.out.c_str(), a.out.c_str());
}

}  // namespace

void addDemo(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "Simulate the embedded default scenario (an hour: climb, Tolles-Lawson calibration box at 3 km, then\n"
      "GNSS-denied survey lines at 300 m over fields, towns, forest and a lake) and navigate it three ways:\n"
      "magnetometer + vision (every 1 Hz camera frame rendered and run through the vision pipeline against\n"
      "landmarks of the reference imagery, its fix entering the filter --latency seconds after the exposure\n"
      "through the delayed-measurement path), magnetometer only, INS only, with the Cramer-Rao bound of each\n"
      "aiding beside the filter. Prints the accuracy table (the final in-order solutions, and the real-time\n"
      "output as `live`) and the vision figures and writes OUT/summary.json (with a `vision` object: frames,\n"
      "fixes accepted and rejected by reason, fix errors, processing times), the mag + vision lane's solution\n"
      "(solution.h5/.csv at 10 Hz), errors against the truth with the filter's and the CRLB's 1-sigma\n"
      "(errors.csv), magnetometer innovations (innovations.csv), one row per camera frame (vision.csv),\n"
      "truth.csv and map.csv into OUT/, the same for the mag-only lane into OUT/mag_only/, and the plots of\n"
      "`magvis report` for both. --runs N repeats the flight over N seeds and adds the Monte Carlo figures\n"
      "(mean DRMS, average NEES over the runs against its chi-square bounds) in OUT/montecarlo.json.\n"
      "The files of an earlier run in OUT are removed first; summary.json, written last, marks a finished run.\n"
      "SIGINT/SIGTERM stop the flight: the files hold what was computed, summary.json (and montecarlo.json)\n"
      "say \"complete\": false, no plots, exit status 3 (a second signal ends it at once).");
  cmd->add_option("-o,--output", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "Another scenario file instead of the embedded default");
  cmd->add_option("--seed", a->seed, "Override the scenario's seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", a->duration_s, "Stop after this many seconds [s]")->check(CLI::NonNegativeNumber);
  cmd->add_option("--vision-config", a->vision_config,
                  "A run configuration (YAML) whose `vision:` section sets the vision pipeline's options: the\n"
                  "matcher (features, correlation or combined), the detector, the correlator and the gates\n"
                  "(docs/file-formats.md); its other sections are not read here")
      ->check(CLI::ExistingFile);
  cmd->add_option("--imu-rate", a->imu_rate_Hz, "IMU rate of the simulation [Hz] (a multiple of 10)")
      ->check(CLI::Range(10.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--runs", a->runs, "Monte Carlo: fly the scenario with N seeds (seed, seed+1, ...)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "Do not render the plots");
  cmd->add_option("--mag-noise", a->mag_noise_nT,
                  format("Magnetometer measurement 1-sigma the filter (and the CRLB) assume: what is white from\n"
                         "sample to sample [nT] (default: the navigator's, %g nT; the map's error and the bias are\n"
                         "states of their own, docs/mag.md)",
                         engine::NavigatorOptions{}.mag_noise_nT))
      ->check(CLI::PositiveNumber);
  cmd->add_option("--fixes", a->fixes,
                  "Position fixes after the GNSS loss: vision (the camera frames through the vision pipeline),\n"
                  "stand-in (the simulator's fixes with their configured noise and outages; much faster), or auto\n"
                  "(vision when the scenario has a camera)")
      ->check(CLI::IsMember({"auto", "vision", "stand-in"}))
      ->capture_default_str();
  cmd->add_option("--latency", a->latency_s,
                  "Vision: flight time from a frame's exposure until its fix reaches the filter [s] (default: the\n"
                  "scenario's camera.latency_s, 0.3 s; 0: in order)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
