// `magvis simulate SCENARIO.yaml -o flight.h5`: a simulated flight with every
// sensor stream, the truth, the map and the effective scenario.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/io/scenario_file.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/flight_simulator.hpp"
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
  auto sc = io::readScenario(a.scenario);
  if (!sc) fail(sc.error().message);
  sim::Scenario s = *sc;
  if (a.duration_s >= 0.0) s.duration_s = a.duration_s;
  if (a.seed >= 0) s.seed = static_cast<std::uint64_t>(a.seed);

  std::string map_source;
  Result<mag::Map> map = Error{""};
  if (!s.map.file.empty()) {
    map = io::readMap(s.map.file);
    map_source = s.map.file;
  } else {
    map = mag::synthesizeMap(s.map.synthetic);
    map_source = "synthetic (seed " + std::to_string(s.map.synthetic.seed) + ")";
  }
  if (!map) fail(a.scenario + ": map: " + map.error().message);
  std::string warning;
  auto field = mag::loadMainField(s.main_field, &warning);
  if (!field) fail(a.scenario + ": main_field: " + field.error().message);
  if (!warning.empty()) std::fprintf(stderr, "magvis simulate: warning: %s\n", warning.c_str());
  auto world = sim::buildWorld(s, *map, *field, map_source);
  if (!world) fail(a.scenario + ": " + world.error().message);

  auto writer = io::FlightFileWriter::create(a.out, s, *world, *map);
  if (!writer) fail(writer.error().message);
  std::unique_ptr<io::MagnavExportWriter> magnav;
  if (!a.magnav.empty()) {
    auto m = io::MagnavExportWriter::create(a.magnav, s);
    if (!m) fail(a.scenario + ": " + m.error().message);
    magnav = std::move(*m);
  }
  io::SinkPair sink(writer->get(), magnav.get());
  Progress progress(a.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  auto sum = sim::simulate(s, *world, sink, [&](double f) { progress(f); });
  if (!sum) fail(a.scenario + ": " + sum.error().message);
  if (auto r = (*writer)->finish(); !r) fail(r.error().message);
  if (magnav)
    if (auto r = magnav->finish(); !r) fail(r.error().message);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("scenario     %s (%s, seed %llu)\n", a.scenario.c_str(), s.name.c_str(),
              static_cast<unsigned long long>(s.seed));
  std::printf("flight       %.1f s, %zu legs, %.1f km; simulated in %.1f s (%.0fx real time)\n", sum->duration_s,
              world->route.legs.size(), world->route.length_m() / 1e3, wall, sum->duration_s / wall);
  std::printf("map          %s\n", map_source.c_str());
  std::printf("main field   %s%s\n", field->name().c_str(), field->isDipoleFallback() ? " (dipole fallback)" : "");
  std::printf("samples      imu %llu, truth %llu, scalar mag %llu, vector mag %llu, baro %llu, position fixes %llu\n",
              static_cast<unsigned long long>(sum->imu), static_cast<unsigned long long>(sum->truth),
              static_cast<unsigned long long>(sum->scalar_mag), static_cast<unsigned long long>(sum->vector_mag),
              static_cast<unsigned long long>(sum->baro), static_cast<unsigned long long>(sum->fixes));
  std::printf("fix outages  water %llu, forest %llu, cloud %llu\n", static_cast<unsigned long long>(sum->outage_water),
              static_cast<unsigned long long>(sum->outage_forest), static_cast<unsigned long long>(sum->outage_cloud));
  static const char* kTypes[] = {"waypoint", "straight", "racetrack", "survey", "calibration_box"};
  for (std::size_t i = 0; i < sum->item_spans_s.size(); ++i) {
    const auto [first, last] = sum->item_spans_s[i];
    const char* type = kTypes[static_cast<int>(s.trajectory.items[i].type)];
    if (std::isnan(first))
      std::printf("item %zu       %s: not reached\n", i, type);
    else
      std::printf("item %zu       %s: %.1f .. %.1f s\n", i, type, first, last);
  }
  std::printf("wrote %s%s%s\n", a.out.c_str(), magnav ? " and " : "", magnav ? a.magnav.c_str() : "");
}

}  // namespace

void addSimulate(CLI::App& app) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate a flight from a scenario: truth at the IMU rate, IMU, scalar and vector magnetometers,\n"
      "barometer and position fixes, each with its own seeded random stream. Writes one HDF5 flight file\n"
      "(every stream with its timestamps, the truth, the map, the effective scenario; docs/file-formats.md).\n"
      "The same scenario and seed give a bit-identical file. scenarios/default.yaml is the embedded default.");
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
