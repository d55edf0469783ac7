// `magvis map info | upward | synth`: anomaly map tools.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "magvis/io/map_file.hpp"
#include "magvis/mag/continuation.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "cli_util.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

bool isHdf5Path(const std::string& p) {
  const std::string ext = std::filesystem::path(p).extension().string();
  return ext == ".h5" || ext == ".hdf5";
}

// Writes HDF5 for a .h5/.hdf5 path, otherwise a MagNav CSV folder.
Result<void> writeMap(const std::string& path, const mag::Map& m) {
  return isHdf5Path(path) ? io::writeMapH5(path, m) : io::writeMapCsv(path, m);
}

// out.h5 + 500 -> out_500m.h5 ; folder -> folder_500m
std::string levelPath(const std::string& out, double alt) {
  std::ostringstream s;
  s << alt;
  const std::filesystem::path p(out);
  if (isHdf5Path(out)) return (p.parent_path() / (p.stem().string() + "_" + s.str() + "m" + p.extension().string())).string();
  return out + "_" + s.str() + "m";
}

[[noreturn]] void fail(const std::string& msg) { app::fail("map", msg); }

void printInfo(const std::string& path) {
  auto m = io::readMap(path);
  if (!m) fail(m.error().message);
  const mag::MapSummary s = m->summary();
  std::printf("map        %s\n", path.c_str());
  std::printf("grid       %d rows (lat) x %d columns (lon)\n", s.ny, s.nx);
  std::printf("latitude   %.6f .. %.6f deg, step %.6g deg (%.2f m)\n", s.lat_min_deg, s.lat_max_deg, s.dlat_deg, s.dy_m);
  std::printf("longitude  %.6f .. %.6f deg, step %.6g deg (%.2f m)\n", s.lon_min_deg, s.lon_max_deg, s.dlon_deg, s.dx_m);
  std::printf("extent     %.2f km north x %.2f km east\n", (s.ny - 1) * s.dy_m / 1e3, (s.nx - 1) * s.dx_m / 1e3);
  std::printf("altitude   %.2f m (HAE)\n", s.alt_m);
  std::printf("values     min %.3f, max %.3f, mean %.3f, rms %.3f nT\n", s.min_nT, s.max_nT, s.mean_nT, s.rms_nT);
  std::printf("masked     %.2f %% of cells\n", 100.0 * s.masked_fraction);
  if (!m->grid().info.empty()) std::printf("info       %s\n", m->grid().info.c_str());
}

}  // namespace

void addMap(CLI::App& app) {
  CLI::App* map = app.add_subcommand("map", "Anomaly map tools: info, upward continuation, synthetic maps.\n"
                                            "Maps are MagNav.jl HDF5 files (.h5) or MagNav.jl CSV folders.");
  map->require_subcommand(1);

  auto info_path = std::make_shared<std::string>();
  CLI::App* info = map->add_subcommand("info", "Print extent, spacing (deg and m), altitude, value range, masked fraction");
  info->add_option("FILE", *info_path, "Map file (.h5) or CSV folder")->required();
  info->callback([info_path] { printInfo(*info_path); });

  struct UpArgs {
    std::string in, out;
    double dz = 0.0;
    std::vector<double> levels;
    bool no_pad = false;
    double alpha = 0.0;
  };
  auto up = std::make_shared<UpArgs>();
  CLI::App* upward = map->add_subcommand(
      "upward", "Continue a map to another altitude by FFT (exp(-|k| dz), padded with a periodic linear ramp).\n"
                "Downward (negative dz, or levels below the map) needs --alpha > 0 (Tikhonov).");
  upward->add_option("IN", up->in, "Input map")->required();
  upward->add_option("OUT", up->out, "Output map (.h5 or CSV folder); with --levels, one per level named OUT_<alt>m")
      ->required();
  auto* dz = upward->add_option("--dz", up->dz, "Altitude change [m], up > 0");
  auto* lv = upward->add_option("--levels", up->levels, "Target altitudes [m], e.g. 300,500,1000")->delimiter(',');
  dz->excludes(lv);
  upward->add_flag("--no-pad", up->no_pad, "Treat the grid as periodic (no padding), as MagNav.jl upward_fft");
  upward->add_option("--alpha", up->alpha, "Tikhonov regularization for downward continuation [m^2]")
      ->check(CLI::NonNegativeNumber);
  upward->callback([up, dz, lv] {
    if (dz->count() == 0 && lv->count() == 0) fail("give --dz or --levels");
    auto base = io::readMap(up->in);
    if (!base) fail(base.error().message);
    mag::ContinuationOptions o;
    o.pad = !up->no_pad;
    o.alpha_m2 = up->alpha;
    if (dz->count() > 0) {
      auto m = mag::continueMap(*base, up->dz, o);
      if (!m) fail(up->in + ": " + m.error().message);
      if (auto r = writeMap(up->out, *m); !r) fail(r.error().message);
      std::printf("wrote %s (altitude %.2f m)\n", up->out.c_str(), m->grid().alt_m);
      return;
    }
    std::vector<double> alts = up->levels;
    alts.push_back(base->grid().alt_m);
    auto stack = mag::MapStack::build(*base, alts, o);
    if (!stack) fail(up->in + ": " + stack.error().message);
    for (const mag::Map& m : stack->levels()) {
      bool asked = false;
      for (double a : up->levels) asked = asked || a == m.grid().alt_m;
      if (!asked) continue;
      const std::string p = levelPath(up->out, m.grid().alt_m);
      if (auto r = writeMap(p, m); !r) fail(r.error().message);
      std::printf("wrote %s (altitude %.2f m)\n", p.c_str(), m.grid().alt_m);
    }
  });

  auto so = std::make_shared<mag::SyntheticMapOptions>();
  auto synth_out = std::make_shared<std::string>();
  auto extent = std::make_shared<std::vector<double>>(std::vector<double>{20.0, 20.0});
  CLI::App* synth = map->add_subcommand(
      "synth", "Make a seeded synthetic anomaly map (fractal field with quiet and active regions, plus dipoles)");
  synth->add_option("--extent", *extent, "North and east extent [km], e.g. 20,20")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  synth->add_option("--spacing", so->spacing_m, "Grid spacing [m]")->check(CLI::PositiveNumber)->capture_default_str();
  synth->add_option("--alt", so->alt_m, "Map altitude above the source reference [m]")->capture_default_str();
  synth->add_option("--lat", so->lat0_deg, "South-west corner latitude [deg]")->check(CLI::Range(-85.0, 85.0))->capture_default_str();
  synth->add_option("--lon", so->lon0_deg, "South-west corner longitude [deg]")->check(CLI::Range(-180.0, 180.0))->capture_default_str();
  synth->add_option("--rms", so->rms_nT, "RMS anomaly of the map [nT]")->check(CLI::PositiveNumber)->capture_default_str();
  synth->add_option("--beta", so->spectral_exponent, "Spectral exponent of the source field")->capture_default_str();
  synth->add_option("--dipoles", so->dipoles, "Number of buried dipoles")->check(CLI::NonNegativeNumber)->capture_default_str();
  synth->add_option("--seed", so->seed, "Random seed")->capture_default_str();
  synth->add_option("-o,--output", *synth_out, "Output map (.h5 or CSV folder)")->required();
  synth->callback([so, synth_out, extent] {
    so->extent_north_m = (*extent)[0] * 1e3;
    so->extent_east_m = (*extent)[1] * 1e3;
    auto m = mag::synthesizeMap(*so);
    if (!m) fail(m.error().message);
    if (auto r = writeMap(*synth_out, *m); !r) fail(r.error().message);
    const mag::MapSummary s = m->summary();
    std::printf("wrote %s: %d x %d cells, rms %.1f nT, range %.1f .. %.1f nT\n", synth_out->c_str(), s.ny, s.nx,
                s.rms_nT, s.min_nT, s.max_nT);
  });
}

}  // namespace magvis::app
