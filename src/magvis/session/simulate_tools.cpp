#include "magvis/session/simulate_tools.hpp"

#include <chrono>
#include <cmath>
#include <memory>

#include "magvis/session/flight_writers.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/sim/magnetic_world.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

Result<SimulationSetup> setUpSimulation(const sim::Scenario& s, const std::string& name) {
  SimulationSetup r;
  r.scenario = s;
  r.name = name;
  std::shared_ptr<const sim::CrustalTruth> truth;
  if (!s.map.file.empty()) {
    auto map = io::readMap(s.map.file);
    if (!map) return Error{name + ": map: " + map.error().message};
    r.map = std::move(*map);
    r.map_source = s.map.file;
  } else {
    auto mw = sim::buildMagneticWorld(s);
    if (!mw) return Error{name + ": " + mw.error().message};
    r.map = std::move(mw->map);
    r.map_source = mw->source;
    truth = mw->truth;
  }
  auto field = mag::loadMainField(s.main_field, &r.field_warning);
  if (!field) return Error{name + ": main_field: " + field.error().message};
  auto world = sim::buildWorld(s, *r.map, *field, r.map_source, truth);
  if (!world) return Error{name + ": " + world.error().message};
  r.world.emplace(std::move(*world));
  return r;
}

Result<SimulationReport> simulateToFiles(const SimulationSetup& setup, const SimulationFiles& files,
                                         const std::function<void(double)>& progress, const std::function<bool()>& stop,
                                         const std::function<std::string()>& interrupted) {
  const sim::Scenario& s = setup.scenario;
  const sim::SimulationWorld& world = *setup.world;
  if (auto r = sim::checkSimulationSize(s, world); !r) return Error{setup.name + ": " + r.error().message};
  auto writer = FlightFileWriter::create(files.flight, s, world, *setup.map);
  if (!writer) return writer.error();
  std::unique_ptr<MagnavExportWriter> magnav;
  if (!files.magnav.empty()) {
    auto m = MagnavExportWriter::create(files.magnav, s);
    if (!m) return Error{setup.name + ": " + m.error().message};
    magnav = std::move(*m);
  }
  SinkPair sink(writer->get(), magnav.get());
  const auto t0 = std::chrono::steady_clock::now();
  auto sum = sim::simulate(s, world, sink, progress, stop);
  if (!sum) return Error{setup.name + ": " + sum.error().message};
  std::string why;
  if (sum->stopped) {
    why = interrupted ? interrupted() : std::string();
    why = format("%s after %.3f s of flight", why.empty() ? "stopped" : ("stopped by " + why).c_str(), sum->duration_s);
  }
  if (auto w = (*writer)->finish(why); !w) return w.error();
  if (magnav)
    if (auto w = magnav->finish(!sum->stopped); !w) return w.error();

  SimulationReport r;
  r.complete = !sum->stopped;
  r.written.flight = (*writer)->written();
  if (magnav) r.written.magnav = files.magnav + (sum->stopped ? PartialFile::kSuffix : "");
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.scenario_file = setup.name;
  r.scenario_name = s.name;
  r.seed = s.seed;
  r.summary = std::move(*sum);
  r.legs = world.route.legs.size();
  r.route_length_m = world.route.length_m();
  r.map_source = setup.map_source;
  r.field_name = world.main_field.description();
  r.dipole_fallback = world.main_field.isDipoleFallback();
  static const char* kTypes[] = {"waypoint", "straight", "racetrack", "survey", "calibration_box"};
  for (const auto& item : s.trajectory.items) r.item_types.emplace_back(kTypes[static_cast<int>(item.type)]);
  r.files = files;
  return r;
}

std::string text(const SimulationReport& r) {
  const sim::SimulationSummary& sum = r.summary;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::string t = format("scenario     %s (%s, seed %llu)\n", r.scenario_file.c_str(), r.scenario_name.c_str(),
                         u(r.seed));
  t += format("flight       %.1f s, %zu legs, %.1f km; simulated in %.1f s (%.0fx real time)\n", sum.duration_s, r.legs,
              r.route_length_m / 1e3, r.wall_s, sum.duration_s / r.wall_s);
  t += format("map          %s\n", r.map_source.c_str());
  t += format("main field   %s%s\n", r.field_name.c_str(), r.dipole_fallback ? " (dipole fallback)" : "");
  t += format("samples      imu %llu, truth %llu, scalar mag %llu, vector mag %llu, baro %llu, position fixes %llu\n",
              u(sum.imu), u(sum.truth), u(sum.scalar_mag), u(sum.vector_mag), u(sum.baro), u(sum.fixes));
  t += format("fix outages  water %llu, forest %llu, cloud %llu\n", u(sum.outage_water), u(sum.outage_forest),
              u(sum.outage_cloud));
  for (std::size_t i = 0; i < sum.item_spans_s.size(); ++i) {
    const auto [first, last] = sum.item_spans_s[i];
    const char* type = i < r.item_types.size() ? r.item_types[i].c_str() : "?";
    if (std::isnan(first))
      t += format("item %zu       %s: not reached\n", i, type);
    else
      t += format("item %zu       %s: %.1f .. %.1f s\n", i, type, first, last);
  }
  const bool magnav = !r.written.magnav.empty();
  return t + format("wrote %s%s%s%s\n", r.written.flight.c_str(), magnav ? " and " : "",
                    magnav ? r.written.magnav.c_str() : "",
                    r.complete ? "" : " (incomplete: stopped before the end of the flight)");
}

}  // namespace magvis::session
