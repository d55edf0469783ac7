// Test fixture for the hostile-input tests of `magvis run` on magvis-flight
// files: a short seeded flight of the default scenario (20 s, the IMU at
// 400 Hz) written through the flight file writer with one stream tampered.
//   hostile_flight_fixture SCENARIO.yaml MODE OUT.h5
// MODE:
//   clean            as simulated
//   dup_first_imu    the first IMU row written twice
//   dup_all_imu      every IMU row written twice
//   reversed_imu     the IMU rows in reverse order (time decreasing)
//   ns_first_step    the second IMU row stamped 10 ns after the first (its
//                    dt_s kept: its interval overlaps the first row's)
//   nan_imu          every IMU increment NaN (the times kept)
//   nan_first_truth  the first truth row's position, velocity and attitude NaN
//   lat114_truth     the first truth row's latitude 114 deg
//   zero_quat_truth  the first truth row's attitude quaternion (0, 0, 0, 0)
//   map_hole         the flight's own map (/map) with a hole: the cells within
//                    500 m of the start masked and NaN (the simulated field
//                    itself is whole), so the first seconds fly over no map
//   map_0_360        the flight's own map given in 0..360 deg longitudes (the
//                    same grid, its longitudes + 360 deg): a western flight
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "magvis/config/scenario_file.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/session/flight_writers.hpp"
#include "magvis/session/simulate_tools.hpp"

using namespace magvis;

namespace {

// Forwards every stream to the file writer, the IMU and the first truth row
// changed as the mode asks.
class Tamper : public sim::SimulationSink {
 public:
  Tamper(sim::SimulationSink& out, std::string mode) : out_(out), mode_(std::move(mode)) {}

  void imu(const ImuSample& m) override {
    ImuSample s = m;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (mode_ == "nan_imu") {
      s.dtheta_b = Vec3::Constant(nan);
      s.dv_b = Vec3::Constant(nan);
    }
    if (mode_ == "ns_first_step" && n_imu_ == 1) {
      s.t = first_t_ + nanoseconds(10);
    }
    if (n_imu_ == 0) first_t_ = s.t;
    ++n_imu_;
    if (mode_ == "reversed_imu") {
      held_.push_back(s);
      return;
    }
    out_.imu(s);
    if (mode_ == "dup_all_imu" || (mode_ == "dup_first_imu" && n_imu_ == 1)) out_.imu(s);
  }
  void truth(const TruthSample& t, const Vec3& euler, const ins::NavState& free_ins, std::size_t leg) override {
    TruthSample x = t;
    if (n_truth_++ == 0) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      if (mode_ == "nan_first_truth") {
        x.lat_rad = x.lon_rad = x.h_m = nan;
        x.v_eb_n = Vec3::Constant(nan);
        x.q_n_b = Quat(nan, nan, nan, nan);
      } else if (mode_ == "lat114_truth") {
        x.lat_rad = 114.0 * constants::kDegToRad;
      } else if (mode_ == "zero_quat_truth") {
        x.q_n_b = Quat(0.0, 0.0, 0.0, 0.0);
      }
    }
    out_.truth(x, euler, free_ins, leg);
  }
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& terms) override { out_.scalarMag(s, terms); }
  void vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) override { out_.vectorMag(s, e, a); }
  void baro(const BaroSample& s, double t, double b) override { out_.baro(s, t, b); }
  void fix(const PositionFix& f) override { out_.fix(f); }
  void fixOutage(Time t, sim::FixOutageReason r) override { out_.fixOutage(t, r); }
  // The reversed IMU rows, after the simulation.
  void finish() {
    for (auto it = held_.rbegin(); it != held_.rend(); ++it) out_.imu(*it);
  }

 private:
  sim::SimulationSink& out_;
  std::string mode_;
  std::size_t n_imu_ = 0, n_truth_ = 0;
  Time first_t_;
  std::vector<ImuSample> held_;
};

int fail(const std::string& msg) {
  std::fprintf(stderr, "hostile_flight_fixture: %s\n", msg.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: hostile_flight_fixture SCENARIO.yaml MODE OUT.h5\n");
    return 2;
  }
  const std::string mode = argv[2], out = argv[3];
  static const char* kModes[] = {"clean",           "dup_first_imu", "dup_all_imu",     "reversed_imu",
                                 "ns_first_step",   "nan_imu",       "nan_first_truth", "lat114_truth",
                                 "zero_quat_truth", "map_hole",      "map_0_360"};
  bool known = false;
  for (const char* m : kModes) known = known || mode == m;
  if (!known) return fail("unknown mode '" + mode + "'");
  auto sc = config::readScenario(argv[1]);
  if (!sc) return fail(sc.error().message);
  sim::Scenario s = *sc;
  s.duration_s = 20.0;
  s.camera.enabled = false;
  auto setup = session::setUpSimulation(s, argv[1]);
  if (!setup) return fail(setup.error().message);
  mag::Map nav_map = *setup->map;
  if (mode == "map_hole") {
    mag::MapGrid g = nav_map.grid();
    const double lat = s.trajectory.start_lat_deg * constants::kDegToRad;
    const double lon = s.trajectory.start_lon_deg * constants::kDegToRad;
    const double rn = geo::metresPerRadianLat(lat, g.alt_m), re = geo::metresPerRadianLon(lat, g.alt_m);
    g.mask.assign(g.values_nT.size(), 1);
    std::size_t holes = 0;
    for (int i = 0; i < g.ny; ++i)
      for (int j = 0; j < g.nx; ++j) {
        const double n = (g.lat0_rad + i * g.dlat_rad - lat) * rn, e = (g.lon0_rad + j * g.dlon_rad - lon) * re;
        if (n * n + e * e > 500.0 * 500.0) continue;
        const auto k = static_cast<std::size_t>(i * g.nx + j);
        g.mask[k] = 0;
        g.values_nT[k] = std::numeric_limits<double>::quiet_NaN();
        ++holes;
      }
    auto m = mag::Map::create(std::move(g), "map_hole");
    if (!m) return fail(m.error().message);
    nav_map = std::move(*m);
    std::printf("map hole: %zu cells\n", holes);
  } else if (mode == "map_0_360") {
    mag::MapGrid g = nav_map.grid();
    g.lon0_rad += 2.0 * constants::kPi;
    auto m = mag::Map::create(std::move(g), "map_0_360");
    if (!m) return fail(m.error().message);
    nav_map = std::move(*m);
    std::printf("map longitudes %.6f .. %.6f deg\n", nav_map.grid().lon0_rad * constants::kRadToDeg,
                nav_map.lonMax() * constants::kRadToDeg);
  }
  auto writer = session::FlightFileWriter::create(out, s, *setup->world, nav_map);
  if (!writer) return fail(writer.error().message);
  Tamper sink(**writer, mode);
  if (auto r = sim::simulate(s, *setup->world, sink); !r) return fail(r.error().message);
  sink.finish();
  if (auto r = (*writer)->finish(); !r) return fail(r.error().message);
  std::printf("wrote %s (%s)\n", out.c_str(), mode.c_str());
  return 0;
}
