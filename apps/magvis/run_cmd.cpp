// `magvis run FLIGHT.h5 -o OUT/`: replays a recorded flight through the
// session (session::runFlight, or session::runFlatFlight for MagNav.jl / SGL
// flat files) and prints and writes its figures.
#include <cstdio>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/core/format.hpp"
#include "magvis/session/compensation_tools.hpp"
#include "magvis/session/run_flat.hpp"
#include "magvis/session/run_flight.hpp"
#include "stop_signals.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("run", msg); }

struct RunArgs {
  std::string out = "magvis-run", calibrate;
  session::FlightRunOptions flight;
  std::string mode = "auto";
  session::FlatRunOptions flat;  // the options only flat files use
};

// summary.json last (the mark of a finished run), then what was written; a
// run stopped by a signal says so and exits with kExitIncomplete.
void written(const std::string& out, session::RunResult& r, const std::string& text) {
  if (!r.complete) r.interrupted = StopSignals::name();
  std::fputs(text.c_str(), stdout);
  if (auto w = writeJson(out + "/summary.json", session::summaryJson(r)); !w) fail(w.error().message);
  const std::size_t solutions = r.lanes.front().solutions;
  std::printf("wrote %s/summary.json, %s/solution.h5 (%zu solutions), solution.csv, errors.csv, innovations.csv,\n"
              "truth.csv and map.csv; plot them with `magvis report %s`\n",
              out.c_str(), out.c_str(), solutions, out.c_str());
  if (!r.complete)
    interrupted("run", format("stopped after %.1f s of the flight; %s/ holds what was computed (solution.h5 with %zu "
                              "solutions, the CSV files, summary.json with \"complete\": false)",
                              r.duration_s, out.c_str(), solutions));
}

void runFlat(const RunArgs& a) {
  const session::FlightRunOptions& g = a.flight;
  if (a.mode == "closed")
    fail(g.flight + ": a flat flight has only an INS solution, no raw IMU: --mode open or magnav");
  if (g.vision) fail(g.flight + ": --vision needs a magvis-flight file (its scenario and truth render the frames)");
  if (!g.tl.empty() || !a.calibrate.empty() || g.fixes_until_s >= 0.0 || g.mag_from_s > 0.0)
    fail(g.flight +
         ": --tl, --calibrate, --fixes-until and --mag-from apply to magvis-flight files; give a compensated "
         "scalar with --mag");
  session::FlatRunOptions o = a.flat;
  o.flight = g.flight;
  o.out = a.out;
  o.map = g.map;
  o.config = g.config;
  o.mode = a.mode == "auto" ? "open" : a.mode;
  o.no_mag = g.no_mag;
  o.no_baro = g.no_baro;
  o.progress = progressLine("run");
  StopSignals signals;
  o.stop = StopSignals::predicate();
  auto r = session::runFlatFlight(o);
  if (!r) fail(r.error().message);
  written(a.out, *r, session::flatText(*r));
}

void run(const RunArgs& a) {
  if (a.mode != "auto" && a.mode != "closed" && a.mode != "open" && a.mode != "magnav")
    fail("--mode " + a.mode + ": expected auto, closed, open or magnav");
  auto kind = session::flightFileKind(a.flight.flight);
  if (!kind) fail(kind.error().message);
  if (*kind == session::FlightFileKind::kFlatIns) return runFlat(a);
  if (a.mode == "open" || a.mode == "magnav")
    fail(a.flight.flight + ": --mode " + a.mode +
         " runs on flat files with an INS solution (ins_lat, …); this file is not one");
  session::FlightRunOptions o = a.flight;
  o.out = a.out;
  o.diurnal = a.flat.diurnal;
  if (!a.calibrate.empty()) {
    auto span = session::parseSegment(a.calibrate);
    if (!span) fail("--calibrate '" + a.calibrate + "': expected t0:t1 [s]");
    o.calibrate_s = *span;
  }
  o.progress = progressLine("run");
  o.warning = [](const std::string& w) { std::fprintf(stderr, "magvis run: warning: %s\n", w.c_str()); };
  StopSignals signals;
  o.stop = StopSignals::predicate();
  auto r = session::runFlight(o);
  if (!r) fail(r.error().message);
  written(a.out, *r, session::flightText(*r));
}

}  // namespace

void addRun(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Replay a recorded flight through the engine, in time order, and say how it was run.\n"
      "  magvis-flight files (`magvis simulate`): closed loop, the strapdown INS on the raw IMU aided by the\n"
      "    magnetometer (on the map), the barometer and position fixes.\n"
      "  MagNav.jl / SGL flat files with an INS solution (ins_lat, ins_lon, ins_alt, ins_roll/pitch/yaw and the\n"
      "    INS velocity): open loop on that INS. The convention is detected from the velocity datasets and\n"
      "    checked: MagNav.jl minimal files (ins_lat/ins_lon in degrees, ins_vn/ins_ve/ins_vd) or SGL files\n"
      "    (ins_lat/ins_lon in radians, ins_vn/ins_vw/ins_vu). --mode magnav runs MagNav.jl's own 18-state\n"
      "    EKF instead of magvis's filter (MagnavCompat, to compare with MagNav.jl).\n"
      "With the truth in the file, prints and writes the accuracy (OUT/summary.json) and the errors against it\n"
      "(OUT/errors.csv); writes the solution at every sample (OUT/solution.h5) and at 10 Hz (OUT/solution.csv),\n"
      "the magnetometer innovations (OUT/innovations.csv), the map (OUT/map.csv); `magvis report OUT` plots\n"
      "them. Every input sample is counted as fused or rejected by reason.\n"
      "The files of an earlier run in OUT are removed first; each file appears under its name when complete, and\n"
      "summary.json, written last, marks a finished run. SIGINT/SIGTERM stop the replay: the files hold what was\n"
      "computed, summary.json says \"complete\": false, exit status 3 (a second signal ends it at once).");
  cmd->add_option("FLIGHT", a->flight.flight, "Flight file (.h5): magvis-flight, or MagNav.jl/SGL flat with ins_*")
      ->required();
  cmd->add_option("--mode", a->mode,
                  "auto (closed on raw IMU, open on an INS solution), closed, open, or magnav (MagNav.jl's EKF)")
      ->capture_default_str();
  cmd->add_option("-o,--output", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--config", a->flight.config,
                  "Filter configuration (YAML, `filter:` section: initial sigmas, bias models, noise, gate,\n"
                  "covariance propagation, IMU grade; docs/file-formats.md)");
  cmd->add_option(
      "--map", a->flight.map,
      "Anomaly map (a map file or folder, or a magvis-flight file: its /map); default: the one in the flight file");
  auto* tl = cmd->add_option("--tl", a->flight.tl, "Tolles-Lawson coefficient file (from `magvis calibrate`)");
  cmd->add_option("--calibrate", a->calibrate, "Fit Tolles-Lawson coefficients on this segment t0:t1 [s] first")
      ->excludes(tl);
  cmd->add_option("--fixes-until", a->flight.fixes_until_s,
                  "Stop using position fixes after this time [s] (GNSS loss)");
  cmd->add_option("--mag-from", a->flight.mag_from_s, "Start using the magnetometer at this time [s]");
  cmd->add_flag("--no-fixes", a->flight.no_fixes, "Do not use position fixes");
  cmd->add_flag("--vision", a->flight.vision,
                "magvis-flight files: re-render the flight's camera frames from its truth (its scenario's camera\n"
                "and imagery) and run them through the vision pipeline; their fixes replace the recorded ones\n"
                "after --fixes-until (OUT/vision.csv, a `vision` object in OUT/summary.json)");
  cmd->add_option("--latency", a->flight.vision_latency_s,
                  "--vision: flight time from a frame's exposure until its fix reaches the filter [s] (default: the\n"
                  "flight scenario's camera.latency_s)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-mag", a->flight.no_mag, "Do not use the magnetometer");
  cmd->add_flag("--no-baro", a->flight.no_baro, "Do not use the barometer");
  cmd->add_option("--mag", a->flat.mag, "Flat files: the compensated scalar magnetometer dataset")
      ->capture_default_str();
  cmd->add_option("--core", a->flat.core,
                  "Flat files: core field to remove: auto (dataset igrf if present, else wmm), wmm, none (the data\n"
                  "are an anomaly), or a dataset name")
      ->capture_default_str();
  cmd->add_option("--diurnal", a->flat.diurnal,
                  "Subtract a measured temporal variation from the scalar magnetometer. Flat files: the dataset\n"
                  "(e.g. diurnal). magvis-flight files: base_station, the file's /base_station record (a ground\n"
                  "magnetometer, scenario section base_station), less its median, interpolated to each reading");
  cmd->add_option("--year", a->flat.year, "Flat files: decimal year for the WMM (with --core wmm)");
  cmd->add_option("--imu-grade", a->flat.imu_grade,
                  "Flat files: grade of the recorded INS for the error model: navigation (default), tactical,\n"
                  "consumer, perfect");
  cmd->add_option(
      "--mag-noise", a->flat.mag_noise_nT,
      "Flat files: magnetometer measurement 1-sigma incl. map error [nT] (default 0.4 nT, or the --config file's;\n"
      "MagNav.jl's 1 nT with --mode magnav)");
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
