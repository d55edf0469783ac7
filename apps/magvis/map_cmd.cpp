// `magvis map info | upward | synth`: anomaly map tools.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "magvis/session/map_tools.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("map", msg); }

}  // namespace

void addMap(CLI::App& app) {
  CLI::App* map = app.add_subcommand("map", "Anomaly map tools: info, upward continuation, synthetic maps.\n"
                                            "Maps are MagNav.jl HDF5 files (.h5) or MagNav.jl CSV folders.");
  map->require_subcommand(1);

  auto info_path = std::make_shared<std::string>();
  CLI::App* info = map->add_subcommand("info",
                                       "Print extent, spacing (deg and m), altitude, value range, masked fraction");
  info->add_option("FILE", *info_path, "Map file (.h5) or CSV folder")->required();
  info->callback([info_path] {
    auto t = session::mapInfo(*info_path);
    if (!t) fail(t.error().message);
    std::fputs(t->c_str(), stdout);
  });

  struct UpArgs {
    session::UpwardRequest r;
    double dz = 0.0;
    bool no_pad = false;
  };
  auto up = std::make_shared<UpArgs>();
  CLI::App* upward = map->add_subcommand(
      "upward", "Continue a map to another altitude by FFT (exp(-|k| dz), padded with a periodic linear ramp).\n"
                "Downward (negative dz, or levels below the map) needs --alpha > 0 (Tikhonov).");
  upward->add_option("IN", up->r.in, "Input map")->required();
  upward->add_option("OUT", up->r.out, "Output map (.h5 or CSV folder); with --levels, one per level named OUT_<alt>m")
      ->required();
  auto* dz = upward->add_option("--dz", up->dz, "Altitude change [m], up > 0");
  auto* lv = upward->add_option("--levels", up->r.levels_m, "Target altitudes [m], e.g. 300,500,1000")->delimiter(',');
  dz->excludes(lv);
  upward->add_flag("--no-pad", up->no_pad, "Treat the grid as periodic (no padding), as MagNav.jl upward_fft");
  upward->add_option("--alpha", up->r.options.alpha_m2, "Tikhonov regularization for downward continuation [m^2]")
      ->check(CLI::NonNegativeNumber);
  upward
      ->add_option("--threads", up->r.options.threads,
                   "FFT threads; 0 = automatic (every hardware thread, at most 8, for grids of 512^2 cells or more)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  upward->callback([up, dz, lv] {
    if (dz->count() == 0 && lv->count() == 0) fail("give --dz or --levels");
    session::UpwardRequest r = up->r;
    if (dz->count() > 0) r.dz_m = up->dz;
    r.options.pad = !up->no_pad;
    auto w = session::continueMapFile(
        r, [](const session::MapFileWritten& f) { std::fputs(session::text(f).c_str(), stdout); });
    if (!w) fail(w.error().message);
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
  synth->add_option("--lat", so->lat0_deg, "South-west corner latitude [deg]")
      ->check(CLI::Range(-85.0, 85.0))
      ->capture_default_str();
  synth->add_option("--lon", so->lon0_deg, "South-west corner longitude [deg]")
      ->check(CLI::Range(-180.0, 180.0))
      ->capture_default_str();
  synth->add_option("--rms", so->rms_nT, "RMS anomaly of the map [nT]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  synth->add_option("--beta", so->spectral_exponent, "Spectral exponent of the source field")->capture_default_str();
  synth->add_option("--dipoles", so->dipoles, "Number of buried dipoles")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  synth->add_option("--seed", so->seed, "Random seed")->capture_default_str();
  synth->add_option("-o,--output", *synth_out, "Output map (.h5 or CSV folder)")->required();
  synth->callback([so, synth_out, extent] {
    so->extent_north_m = (*extent)[0] * 1e3;
    so->extent_east_m = (*extent)[1] * 1e3;
    auto t = session::synthesizeMapFile(*so, *synth_out);
    if (!t) fail(t.error().message);
    std::fputs(t->c_str(), stdout);
  });
}

}  // namespace magvis::app
