// `magvis map info | convert | upward | synth | grid`: anomaly map tools.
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

// --crs and --alt: what a foreign raster may not say about itself.
void addReadOptions(CLI::App* c, io::MapReadOptions& o, std::shared_ptr<double> alt, CLI::Option** alt_opt) {
  c->add_option("--crs", o.crs,
                "CRS of an input that names none (GXF often): EPSG:4326 (lon/lat WGS-84), EPSG:326ZZ (UTM zone ZZ N), "
                "WKT or PROJ");
  *alt_opt = c->add_option(
      "--alt", *alt, "Altitude of the input map surface above the ellipsoid [m], for a raster without an ALT band");
}

}  // namespace

void addMap(CLI::App& app) {
  CLI::App* map = app.add_subcommand(
      "map",
      "Anomaly map tools: info, convert, upward continuation, synthetic maps, maps gridded from survey lines.\n"
      "Maps are read from MagNav.jl HDF5 (.h5), MATLAB (.mat, v5 and v7.3), CSV folders and every raster GDAL\n"
      "reads (GeoTIFF, GXF, netCDF, ERS, Surfer GRD, ...; projected grids are resampled onto longitude/latitude,\n"
      "no-data cells are masked). They are written by extension: .h5 .mat .tif (MAMMAL GeoTIFF: bands F, STD,\n"
      "dX/dY, ALT) .nc .ers .grd, or a CSV folder for a path without one.");
  map->require_subcommand(1);

  struct ReadArgs {
    io::MapReadOptions o;
    std::shared_ptr<double> alt = std::make_shared<double>(0.0);
    CLI::Option* alt_opt = nullptr;
    io::MapReadOptions options() const {
      io::MapReadOptions r = o;
      if (alt_opt->count() > 0) r.alt_m = *alt;
      return r;
    }
  };
  auto info_path = std::make_shared<std::string>();
  auto info_read = std::make_shared<ReadArgs>();
  CLI::App* info = map->add_subcommand(
      "info", "Print extent, spacing (deg and m), altitude, value range, masked share, 1 sigma, format, CRS, bands");
  info->add_option("FILE", *info_path, "Map file or CSV folder")->required();
  addReadOptions(info, info_read->o, info_read->alt, &info_read->alt_opt);
  info->callback([info_path, info_read] {
    auto t = session::mapInfo(*info_path, info_read->options());
    if (!t) fail(t.error().message);
    std::fputs(t->c_str(), stdout);
  });

  struct ConvertArgs {
    std::string in, out;
    bool gradients = false;
    ReadArgs read;
  };
  auto cv = std::make_shared<ConvertArgs>();
  CLI::App* convert = map->add_subcommand(
      "convert", "Convert a map between formats (the output's by its extension); says what the output cannot hold");
  convert->add_option("IN", cv->in, "Input map")->required();
  convert->add_option("OUT", cv->out, "Output map: .h5 .mat .tif .nc .ers .grd, or a CSV folder")->required();
  convert->add_flag("--gradients", cv->gradients, "GeoTIFF: add the dX (east) and dY (north) gradient bands [nT/m]");
  addReadOptions(convert, cv->read.o, cv->read.alt, &cv->read.alt_opt);
  convert->callback([cv] {
    auto t = session::convertMapFile(cv->in, cv->out, cv->read.options(), cv->gradients);
    if (!t) fail(t.error().message);
    std::fputs(t->c_str(), stdout);
  });

  struct UpArgs {
    session::UpwardRequest r;
    double dz = 0.0;
    bool no_pad = false;
    ReadArgs read;
  };
  auto up = std::make_shared<UpArgs>();
  CLI::App* upward = map->add_subcommand(
      "upward", "Continue a map to another altitude by FFT (exp(-|k| dz), padded with a periodic linear ramp).\n"
                "Downward (negative dz, or levels below the map) needs --alpha > 0 (Tikhonov).");
  upward->add_option("IN", up->r.in, "Input map")->required();
  upward
      ->add_option("OUT", up->r.out, "Output map (format by extension); with --levels, one per level named OUT_<alt>m")
      ->required();
  auto* dz = upward->add_option("--dz", up->dz, "Altitude change [m], up > 0");
  auto* lv = upward->add_option("--levels", up->r.levels_m, "Target altitudes [m], e.g. 300,500,1000")->delimiter(',');
  dz->excludes(lv);
  upward->add_flag("--no-pad", up->no_pad, "Treat the grid as periodic (no padding), as MagNav.jl upward_fft");
  upward->add_option("--alpha", up->r.options.alpha_m2, "Tikhonov regularization for downward continuation [m^2]")
      ->check(CLI::NonNegativeNumber);
  addReadOptions(upward, up->read.o, up->read.alt, &up->read.alt_opt);
  upward
      ->add_option("--threads", up->r.options.threads,
                   "FFT threads; 0 = automatic (every hardware thread, at most 8, for grids of 512^2 cells or more)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  upward->callback([up, dz, lv] {
    if (dz->count() == 0 && lv->count() == 0) fail("give --dz or --levels");
    session::UpwardRequest r = up->r;
    r.read = up->read.options();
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
  synth->add_option("-o,--output", *synth_out, "Output map (format by extension, e.g. .h5 or .tif)")->required();
  synth->callback([so, synth_out, extent] {
    so->extent_north_m = (*extent)[0] * 1e3;
    so->extent_east_m = (*extent)[1] * 1e3;
    auto t = session::synthesizeMapFile(*so, *synth_out);
    if (!t) fail(t.error().message);
    std::fputs(t->c_str(), stdout);
  });

  auto gr = std::make_shared<session::GridRequest>();
  auto max_dist = std::make_shared<double>(0.0);
  auto no_level = std::make_shared<bool>(false);
  auto alt = std::make_shared<double>(0.0);
  CLI::App* grid = map->add_subcommand(
      "grid",
      "Make an anomaly map from survey lines: tie-line levelling (least-squares line offsets at the crossings),\n"
      "minimum-curvature gridding (GMT surface -T0's problem) and a per-cell 1 sigma from the crossing residuals\n"
      "and the distance to the nearest data. The input is a flat flight file (HDF5, CSV or MAT) with columns\n"
      "line, lat, lon [deg], alt [m] and the field [nT] (magvis convert of an SGL XYZ file, or a simulated\n"
      "survey). Cells far from the data, or beyond the outermost lines, are masked.");
  grid->add_option("LINES", gr->in, "Survey lines (flat flight file)")->required();
  grid->add_option("-o,--output", gr->out, "Output map (format by extension: .h5, .tif, ...)")->required();
  grid->add_option("--cell", gr->options.cell_m, "Cell size at the centre latitude [m]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  grid->add_option("--field", gr->read.field, "The field column to grid [nT] (SGL: mag_1_igrf, the anomaly)")
      ->capture_default_str();
  grid->add_flag("--no-level", *no_level, "Grid the values as they are, without tie-line levelling");
  grid->add_option("--smoothing", gr->options.smoothing,
                   "Weight of the curvature against the data, per node (larger: smoother, looser fit)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  auto* md = grid->add_option("--max-distance", *max_dist,
                              "Mask cells farther than this from any sample [m] (default: 1.5 x the 99th percentile "
                              "of the nodes' distance to the data)");
  md->check(CLI::PositiveNumber);
  auto* al = grid->add_option("--alt", *alt, "Map altitude [m] (default: the samples' mean altitude)");
  grid->add_flag("--drop-missing", gr->read.drop_missing,
                 "Leave out rows with a missing value (NaN, an XYZ dummy) and count them, instead of an error");
  grid->callback([gr, max_dist, no_level, alt, md, al] {
    session::GridRequest r = *gr;
    r.options.level = !*no_level;
    if (md->count() > 0) r.options.max_distance_m = *max_dist;
    if (al->count() > 0) r.options.alt_m = *alt;
    auto t = session::gridMapFile(r);
    if (!t) fail(t.error().message);
    std::fputs(t->c_str(), stdout);
  });
}

}  // namespace magvis::app
