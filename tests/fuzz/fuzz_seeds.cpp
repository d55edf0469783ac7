// Writes the seed corpus of one file fuzzer into a folder: small valid files
// made by magvis's own writers (and a few hand-written texts where magvis has
// no writer: survey XYZ, world files), so that fuzzing starts past the
// signatures and the layouts (an HDF5 file of random bytes rarely gets past
// its superblock).
//   fuzz_seeds TARGET FOLDER    TARGET: map_h5, map_csv, ... (the fuzzer's name without fuzz_)
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "magvis/config/run_config.hpp"
#include "magvis/config/scenario_file.hpp"
#include "magvis/config/tl_coefficients.hpp"
#include "magvis/io/flat_table.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/net/log.hpp"
#include "magvis/session/flight_writers.hpp"
#include "magvis/sim/calibration_flight.hpp"
#include "magvis/vision/camera.hpp"

namespace {

using namespace magvis;
namespace fs = std::filesystem;

fs::path g_dir;  // the output folder

bool check(const Result<void>& r) {
  if (!r) std::fprintf(stderr, "fuzz_seeds: %s\n", r.error().message.c_str());
  return r.ok();
}

bool writeText(const std::string& name, const std::string& text) {
  std::ofstream out(g_dir / name, std::ios::binary);
  out << text;
  return static_cast<bool>(out);
}

/// A ny × nx map with a mask (one cell off) and, when asked, a per-cell σ.
mag::Map smallMap(int ny, int nx, bool sigma) {
  mag::MapGrid g;
  g.ny = ny;
  g.nx = nx;
  g.lat0_rad = 0.68;
  g.lon0_rad = -1.66;
  g.dlat_rad = 1e-5;
  g.dlon_rad = 2e-5;
  g.alt_m = 350.0;
  const int n = nx * ny;
  for (int i = 0; i < n; ++i) g.values_nT.push_back(10.0 * i - 33.25);
  g.mask.assign(static_cast<std::size_t>(n), 1);
  g.mask[static_cast<std::size_t>(n / 2)] = 0;
  if (sigma) g.sigma_nT.assign(static_cast<std::size_t>(n), 2.5);
  auto m = mag::Map::create(std::move(g));
  if (!m) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", m.error().message.c_str());
    std::exit(1);
  }
  return *m;
}

bool mapH5() {
  return check(io::writeMapH5((g_dir / "map_3x4.h5").string(), smallMap(3, 4, true))) &&
         check(io::writeMapH5((g_dir / "map_4x4.h5").string(), smallMap(4, 4, false)));
}

/// The files of a CSV map folder joined by NUL bytes (fuzz_map_csv's input).
bool mapCsv() {
  int k = 0;
  for (const bool sigma : {false, true}) {
    const fs::path tmp = g_dir / ("csv_folder_" + std::to_string(k));
    if (!check(io::writeMapCsv(tmp.string(), smallMap(3, 4, sigma)))) return false;
    std::string joined;
    int i = 0;
    for (const char* f : {"xx.csv", "yy.csv", "alt.csv", "map.csv", "mask.csv", "std.csv"}) {
      if (!fs::exists(tmp / f)) break;
      std::ifstream in(tmp / f, std::ios::binary);
      std::stringstream ss;
      ss << in.rdbuf();
      if (i++ > 0) joined.push_back('\0');
      joined += ss.str();
    }
    fs::remove_all(tmp);
    if (!writeText("map_" + std::to_string(k++) + ".csvs", joined)) return false;
  }
  return true;
}

bool mapGdal() {
  const mag::Map m = smallMap(3, 4, true);
  if (!check(io::writeMapGeoTiff((g_dir / "map.tif").string(), m, true))) return false;
  if (!check(io::writeMapRaster((g_dir / "map.nc").string(), "netCDF", m))) return false;
  if (!check(io::writeMapRaster((g_dir / "map.grd").string(), "GS7BG", m))) return false;
  // A projected grid (UTM zone 15N), resampled by the reader, and one without a CRS.
  const std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  const std::vector<io::GeoTiffBand> bands = {{"F", &v}};
  if (!check(io::writeRaster((g_dir / "utm.tif").string(), "GTiff", 4, 3,
                             {500000.0, 100.0, 0.0, 5000000.0, 0.0, -100.0}, "EPSG:32615", bands)))
    return false;
  // GDAL's side files (map.grd.aux.xml: the Surfer grid's CRS) are not inputs.
  for (const auto& e : fs::directory_iterator(g_dir))
    if (e.path().extension() == ".xml") fs::remove(e.path());
  return true;
}

sim::Scenario smallScenario() {
  sim::Scenario s;
  s.name = "fuzz-seed";
  s.seed = 7;
  sim::PlanItem w;
  w.to.north_m = 4000.0;
  s.trajectory.items.push_back(w);
  return s;
}

Time ms(std::int64_t v) { return milliseconds(v); }

/// The same magvis-flight file with every dataset contiguous: the writer's
/// streams are chunked by 4096 rows (2 MB of mostly unused chunk space for a
/// few rows), too large for a seed. The terrain is left out (not read).
bool compactFlight(const std::string& from, const std::string& to) {
  auto in = io::H5File::open(from);
  if (!in) return check(in.error());
  auto out = io::H5File::open(to, io::H5File::Mode::kTruncate);
  if (!out) return check(out.error());
  if (!check(out->writeStringAttribute("/", "format", io::kFlightFormat)) ||
      !check(out->writeScalarAttribute("/", "version", io::kFlightVersion)))
    return false;
  auto yaml = in->readString("/scenario");
  if (!yaml || !check(out->writeString("/scenario", *yaml))) return false;
  for (const char* name :
       {"/imu", "/truth", "/scalar_mag", "/vector_mag", "/baro", "/position_fix", "/position_fix_has_height",
        "/position_fix_outage", "/map/map", "/map/xx", "/map/yy", "/map/alt", "/map/mask"}) {
    auto a = in->read(name);
    if (!a) return check(a.error());
    if (!check(out->write(name, *a))) return false;
    if (auto cols = in->readStringAttribute(name, "columns"))
      if (!check(out->writeStringAttribute(name, "columns", *cols))) return false;
  }
  std::error_code ec;
  fs::remove(from, ec);
  return true;
}

/// A magvis-flight file of a few known samples of every stream.
bool flightH5() {
  const sim::Scenario s = smallScenario();
  auto terrain = std::make_shared<const sim::TerrainMap>(sim::RouteFrame::at(geo::Lla{0.68, -1.66, 0.0}), 0.0, 0.0,
                                                         500.0, 500.0, sim::TerrainOptions{100.0});
  sim::SimulationWorld w{sim::Route{},
                         mag::MainField::dipoleFallback(),
                         nullptr,
                         terrain,
                         sim::AircraftFieldModel{},
                         sim::exampleTlCoefficients(),
                         "fuzz seed map",
                         nullptr};
  auto writer = session::FlightFileWriter::create((g_dir / "flight.h5").string(), s, w, smallMap(3, 4, false));
  if (!writer) return check(writer.error());
  session::FlightFileWriter& f = **writer;
  for (int i = 1; i <= 4; ++i)
    f.imu(ImuSample{ms(10 * i), ms(10), Vec3(1e-4 * i, -2e-4, 3e-4), Vec3(0.01, 0.02 * i, -0.0981)});
  for (int i = 1; i <= 2; ++i) {
    TruthSample t;
    t.t = ms(20 * i);
    t.lat_rad = 0.68001;
    t.lon_rad = -1.66002;
    t.h_m = 401.0;
    t.v_eb_n = Vec3(60.0, -1.0, 0.5);
    t.q_n_b = Quat(0.9, 0.1, -0.2, 0.3).normalized();
    t.f_ib_b = Vec3(0.1, 0.2, -9.8);
    t.w_ib_b = Vec3(1e-3, -2e-3, 3e-3);
    f.truth(t, Vec3(0.1, 0.2, 0.3), ins::NavState{}, 1);
    f.scalarMag(ScalarMagSample{ms(20 * i), 51234.5, 1}, sim::ScalarMagTerms{});
    f.vectorMag(VectorMagSample{ms(20 * i), Vec3(20000.0, -1500.0, 45000.0), 1}, Vec3::Zero(), Vec3::Zero());
    f.baro(BaroSample{ms(20 * i), 399.25}, 401.0, -1.75);
    PositionFix x;
    x.t = ms(20 * i);
    x.available = ms(20 * i + 300);
    x.lat_rad = 0.68003;
    x.lon_rad = -1.6601;
    x.h_m = 402.5;
    x.cov_ned_m2 = Vec3(4.0, 5.0, 9.0).asDiagonal();
    x.has_height = i == 1;
    f.fix(x);
  }
  f.fixOutage(ms(30), sim::FixOutageReason::kForest);
  if (!check(f.finish())) return false;
  writer->reset();
  return compactFlight((g_dir / "flight.h5").string(), (g_dir / "flight_compact.h5").string());
}

/// Flat flights of 8 rows at 10 Hz: the MagNav.jl layout (degrees, NED
/// velocity, truth, magnetometers) and the SGL one (radians, north-west-up).
std::vector<std::pair<std::string, VecX>> flatColumns(bool sgl) {
  const int n = 8;
  auto col = [&](double a, double b) {
    VecX v(n);
    for (int i = 0; i < n; ++i) v[i] = a + b * i;
    return v;
  };
  const double d2r = 3.141592653589793 / 180.0;
  const double ls = sgl ? d2r : 1.0;
  std::vector<std::pair<std::string, VecX>> c = {{"tt", col(100.0, 0.1)},
                                                 {"lat", col(39.0, 1e-5)},
                                                 {"lon", col(-95.0, 1e-5)},
                                                 {"alt", col(400.0, 0.0)},
                                                 {"roll", col(0.1, 0.0)},
                                                 {"pitch", col(0.2, 0.0)},
                                                 {"yaw", col(45.0, 0.0)},
                                                 {"ins_lat", col(39.0 * ls, 1e-5 * ls)},
                                                 {"ins_lon", col(-95.0 * ls, 1e-5 * ls)},
                                                 {"ins_alt", col(401.0, 0.0)},
                                                 {"ins_roll", col(0.1, 0.0)},
                                                 {"ins_pitch", col(0.2, 0.0)},
                                                 {"ins_yaw", col(45.0, 0.0)},
                                                 {"mag_1_c", col(51000.0, 1.0)},
                                                 {"mag_1_uc", col(51100.0, 1.5)},
                                                 {"flux_a_x", col(20000.0, 2.0)},
                                                 {"flux_a_y", col(-1500.0, 1.0)},
                                                 {"flux_a_z", col(45000.0, 0.5)},
                                                 {"igrf", col(50900.0, 0.0)},
                                                 {"diurnal", col(3.0, 0.1)},
                                                 {"baro", col(399.0, 0.0)}};
  if (sgl) {
    c.push_back({"ins_vn", col(60.0, 0.0)});
    c.push_back({"ins_vw", col(1.0, 0.0)});
    c.push_back({"ins_vu", col(0.0, 0.0)});
  } else {
    c.push_back({"ins_vn", col(60.0, 0.0)});
    c.push_back({"ins_ve", col(-1.0, 0.0)});
    c.push_back({"ins_vd", col(0.0, 0.0)});
  }
  return c;
}

bool flat(io::FlatFormat format, const char* ext) {
  return check(io::writeFlatTable((g_dir / (std::string("magnav") + ext)).string(), format, flatColumns(false))) &&
         check(io::writeFlatTable((g_dir / (std::string("sgl") + ext)).string(), format, flatColumns(true)));
}

bool xyz() {
  return writeText("columns.xyz", "/ survey XYZ\n"
                                  "/ LINE TIME LAT LONG UTM_Z COMPMAG1 FLUXB_X FLUXB_Y FLUXB_Z\n"
                                  "1003.01 100.0 39.000010 -95.000010 400.0 51000.5 20000.0 -1500.0 45000.0\n"
                                  "1003.01 100.1 39.000020 -95.000020 400.5 * 20001.0 -1501.0 45001.0\n"
                                  "1003.02 100.2 39.000030 -95.000030 401.0 51002.5 20002.0 -1502.0 45002.0\n"
                                  "1003.02 100.3 39.000040 -95.000040 401.5 51003.5 20003.0 -1503.0 45003.0\n") &&
         writeText("line_headers.xyz", "/ TIME LAT LONG COMPMAG1\n"
                                       "Line 1003.01\n"
                                       "100.0 39.0 -95.0 51000.5\n"
                                       "100.1 39.1 -95.1 51001.5\n"
                                       "Tie 2001.00\n"
                                       "100.2 39.2 -95.2 *\n");
}

bool yaml() {
  return writeText("scenario.yaml", config::scenarioToYaml(smallScenario())) &&
         writeText("run_config.yaml", config::runConfigToYaml(config::RunConfig{})) &&
         writeText("filter.yaml", "filter:\n  imu_grade: navigation\n  imu: {gyro_arw_deg_per_rt_hr: 0.002}\n"
                                  "  init_pos_sigma_m: 3.0\n  gate_probability: 0.999\n"
                                  "  covariance_propagation: accumulated\n"
                                  "magnetic_model:\n  name: wmm2025\n  allow_dipole: true\n");
}

bool tl() {
  config::TlCoefficientFile c;
  c.created_utc = "2026-12-12T10:00:00Z";
  c.source_file = "flight.h5";
  c.segment_start_s = 46000.1;
  c.segment_end_s = 47000.3;
  c.rate_Hz = 10.0;
  c.lambda = 0.025;
  c.band = mag::BandOptions{0.1, 0.9, 10.0, 4};
  c.trim = 20;
  c.fit.samples = 10001;
  c.fit.samples_fitted = 9961;
  c.fit.coef = VecX::LinSpaced(c.model.terms.columns(), -1.0, 1.0);
  c.fit.model = c.model;
  if (!check(config::writeTlCoefficients((g_dir / "tl.yaml").string(), c))) return false;
  c.use_scalar_as_bt = true;
  c.model.terms = mag::TlTerms{true, 5, 8, false, true};
  c.model.derivative = mag::TlDerivative::kBackward;
  c.fit.coef = VecX::LinSpaced(c.model.terms.columns(), -2.0, 2.0);
  c.fit.model = c.model;
  return check(config::writeTlCoefficients((g_dir / "tl_modified.yaml").string(), c));
}

bool calibration() {
  vision::Intrinsics k = vision::pinhole(640, 480, 60.0);
  k.dist = {-0.1, 0.01, 1e-4, -2e-4, 0.001};
  return check(vision::writeCalibration((g_dir / "camera.yml").string(), k)) &&
         check(vision::writeCalibration((g_dir / "camera.xml").string(), k));
}

bool world() {
  return writeText("degrees.pgw", "1e-5\n0\n0\n-1e-5\n-95.0\n39.0\n") &&
         writeText("utm.pgw", "0.5\n0.0\n0.0\n-0.5\n500000.25\n4300000.25\n") &&
         writeText("rotated.pgw", "0.433\n0.25\n0.25\n-0.433\n500000\n4300000\n");
}

bool lcmLog() {
  auto w = net::LogWriter::create((g_dir / "stream.lcmlog").string());
  if (!w) return check(w.error());
  const net::WireSample samples[] = {ImuSample{},   ScalarMagSample{}, VectorMagSample{}, BaroSample{},
                                     PositionFix{}, CameraFrameInfo{}, Solution{}};
  std::int64_t t_us = 1700000000000000;
  for (const net::WireSample& s : samples)
    if (!check(w->write(s, 1, 1, t_us += 2500))) return false;
  const std::uint8_t junk[] = {1, 2, 3};
  if (!check(w->write("OTHER_CHANNEL", junk, sizeof junk, t_us += 2500))) return false;
  return check(w->close());
}

}  // namespace

int main(int argc, char** argv) {
  const std::map<std::string, std::function<bool()>> targets = {
      {"map_h5", mapH5},
      {"map_csv", mapCsv},
      {"map_gdal", mapGdal},
      {"flight_h5", flightH5},
      {"flight_flat", [] { return flat(io::FlatFormat::kHdf5, ".h5") && flat(io::FlatFormat::kMat5, ".mat"); }},
      {"flight_csv", [] { return flat(io::FlatFormat::kCsv, ".csv"); }},
      {"xyz", xyz},
      {"yaml", yaml},
      {"tl", tl},
      {"calibration", calibration},
      {"world", world},
      {"lcm_log", lcmLog}};
  if (argc != 3 || targets.count(argv[1]) == 0) {
    std::fprintf(stderr, "usage: fuzz_seeds TARGET FOLDER\n  TARGET:");
    for (const auto& [name, f] : targets) std::fprintf(stderr, " %s", name.c_str());
    std::fprintf(stderr, "\n");
    return 2;
  }
  g_dir = argv[2];
  std::error_code ec;
  fs::create_directories(g_dir, ec);
  return targets.at(argv[1])() ? 0 : 1;
}
