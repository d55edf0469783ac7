// `magvis vision build-db | info | locate | reference | frame`: the vision
// aid's tools. build-db turns a georeferenced image into the landmark database
// (tiles of keypoints, descriptors and world positions); locate runs one camera
// frame through the fix pipeline against it; reference and frame export the
// simulator's procedural imagery and a rendered camera frame, so the tools can
// be tried without imagery of one's own.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/io/scenario_file.hpp"
#include "magvis/io/vision_files.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "magvis/sim/reference_imagery.hpp"
#include "magvis/vision/fix_estimator.hpp"
#include "subcommands.hpp"

namespace magvis::app {

extern const char* const kDefaultScenarioYaml;  // generated from scenarios/default.yaml

namespace {

namespace c = magvis::constants;

[[noreturn]] void fail(const std::string& msg) { app::fail("vision", msg); }

bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// "a,b,c" -> n numbers, or a clear error naming the option.
std::vector<double> numbers(const std::string& option, const std::string& text, std::size_t n) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = text.find(',', pos);
    const std::string tok = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    char* stop = nullptr;
    const double x = std::strtod(tok.c_str(), &stop);
    if (tok.empty() || *stop != '\0' || !std::isfinite(x))
      fail(option + " '" + text + "': '" + tok + "' is not a number");
    v.push_back(x);
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  if (v.size() != n) fail(option + " '" + text + "': expected " + std::to_string(n) + " comma-separated numbers");
  return v;
}

// The scenario's world: its terrain (land cover, clouds) and procedural imagery.
struct ScenarioImagery {
  sim::Scenario s;
  std::unique_ptr<sim::SimulationWorld> world;
  std::shared_ptr<const sim::ProceduralImagery> imagery;
};

ScenarioImagery loadScenario(const std::string& path) {
  auto sc = path.empty() ? io::parseScenario(kDefaultScenarioYaml, "scenarios/default.yaml (embedded)")
                         : io::readScenario(path);
  if (!sc) fail(sc.error().message);
  ScenarioImagery r;
  r.s = *sc;
  const std::string name = path.empty() ? "the default scenario" : path;
  auto map = r.s.map.file.empty() ? mag::synthesizeMap(r.s.map.synthetic) : io::readMap(r.s.map.file);
  if (!map) fail(name + ": map: " + map.error().message);
  std::string warning;
  auto field = mag::loadMainField(r.s.main_field, &warning);
  if (!field) fail(name + ": main_field: " + field.error().message);
  r.s.camera.enabled = true;  // build the camera and its imagery even if the flight would not use them
  auto w = sim::buildWorld(r.s, *map, *field, r.s.map.file.empty() ? "synthetic" : r.s.map.file);
  if (!w) fail(name + ": " + w.error().message);
  r.world = std::make_unique<sim::SimulationWorld>(std::move(*w));
  r.imagery = r.world->camera->reference();
  return r;
}

// ---- build-db --------------------------------------------------------------

struct BuildArgs {
  std::string ref, out, detector = "orb";
  int tile_px = 512, tile_features = 3000, utm_zone = 0;
  bool south = false;
  double terrain_h_m = 0.0;
};

void buildDb(const BuildArgs& a) {
  auto kind = vision::detectorFromString(a.detector);
  if (!kind) fail("--detector: " + kind.error().message);
  auto ref = io::readReference(a.ref, a.tile_px, a.utm_zone, !a.south, a.terrain_h_m);
  if (!ref) fail(ref.error().message);
  vision::DetectorOptions o;
  o.kind = *kind;
  o.tile_features = a.tile_features;
  const vision::TileGrid g = (*ref)->grid();
  io::LandmarkDatabase db;
  db.grid = g;
  db.georef = (*ref)->georef();
  db.detector = o;
  db.source = a.ref;
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t n = 0, empty = 0;
  for (int tr = 0; tr < g.tileRows(); ++tr)
    for (int tc = 0; tc < g.tileCols(); ++tc) {
      vision::LandmarkTile t = vision::buildTile(**ref, tr, tc, o);
      if (t.landmarks.empty()) ++empty;
      n += t.landmarks.size();
      db.tiles.push_back(std::move(t));
    }
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (auto w = io::writeLandmarks(a.out, db); !w) fail(w.error().message);
  std::printf("reference   %s: %d x %d pixels, %.3f m/pixel\n", a.ref.c_str(), g.cols_px, g.rows_px,
              db.georef.gsdAt(0.5 * g.cols_px, 0.5 * g.rows_px));
  std::printf("tiles       %d x %d of %d pixels (%zu without landmarks)\n", g.tileRows(), g.tileCols(), g.tile_px, empty);
  std::printf("landmarks   %zu (%s), %.1f per tile\n", n, vision::toString(o.kind),
              db.tiles.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(db.tiles.size()));
  std::printf("built in    %.2f s; wrote %s\n", dt, a.out.c_str());
}

// ---- info ------------------------------------------------------------------

void info(const std::string& path) {
  auto db = io::readLandmarks(path);
  if (!db) fail(db.error().message);
  std::size_t n = 0;
  for (const auto& t : db->tiles) n += t.landmarks.size();
  const vision::TileGrid& g = db->grid;
  double la0, lo0, la1, lo1;
  db->georef.toLatLon(-0.5, -0.5, la0, lo0);
  db->georef.toLatLon(g.cols_px - 0.5, g.rows_px - 0.5, la1, lo1);
  std::printf("database    %s (from %s)\n", path.c_str(), db->source.c_str());
  std::printf("reference   %d x %d pixels, %.3f m/pixel, terrain at %.1f m\n", g.cols_px, g.rows_px,
              db->georef.gsdAt(0.5 * g.cols_px, 0.5 * g.rows_px), db->georef.terrain_h_m);
  std::printf("corners     %.6f, %.6f deg (north-west) .. %.6f, %.6f deg (south-east)\n", la0 * c::kRadToDeg,
              lo0 * c::kRadToDeg, la1 * c::kRadToDeg, lo1 * c::kRadToDeg);
  std::printf("tiles       %zu of %d x %d, %d pixels\n", db->tiles.size(), g.tileRows(), g.tileCols(), g.tile_px);
  std::printf("landmarks   %zu (%s)\n", n, vision::toString(db->detector.kind));
}

// ---- locate ----------------------------------------------------------------

struct LocateArgs {
  std::string frame, db, camera, prior, attitude = "0,0,0", lever = "0,0,0", mount = "0,0,0";
  double sigma_m = 30.0, tilt_sigma_deg = 0.5, hfov_deg = 60.0;
  double exposure_s = 0.0;
};

void locate(const LocateArgs& a) {
  auto img = vision::readImageFile(a.frame);
  if (!img) fail(img.error().message);
  auto db = io::readLandmarks(a.db);
  if (!db) fail(db.error().message);
  vision::Intrinsics k;
  if (!a.camera.empty()) {
    auto kk = vision::readCalibration(a.camera);
    if (!kk) fail(kk.error().message);
    k = *kk;
  } else {
    k = vision::pinhole(img->cols, img->rows, a.hfov_deg);
  }
  if (k.width != img->cols || k.height != img->rows)
    fail(a.frame + ": the frame is " + std::to_string(img->cols) + " x " + std::to_string(img->rows) +
         " pixels, the camera " + std::to_string(k.width) + " x " + std::to_string(k.height));
  const auto p = numbers("--prior", a.prior, 3), att = numbers("--attitude", a.attitude, 3),
             l = numbers("--lever-arm", a.lever, 3), m = numbers("--mount", a.mount, 3);
  vision::Camera cam(k, vision::downwardMount(Vec3(l[0], l[1], l[2]), m[0], m[1], m[2]));
  auto store = std::make_shared<const vision::LandmarkStore>(db->grid, db->georef, db->detector, std::move(db->tiles));
  vision::FixOptions fo;
  fo.detector.kind = db->detector.kind;
  vision::FixEstimator est(cam, store, fo);
  vision::PosePrior prior;
  prior.lla = geo::Lla{p[0] * c::kDegToRad, p[1] * c::kDegToRad, p[2]};
  prior.cov_ned_m2 = Mat3::Identity() * a.sigma_m * a.sigma_m;
  prior.cov_ned_m2(2, 2) = 10.0 * 10.0;
  prior.C_n_b = geo::eulerToDcm(att[0] * c::kDegToRad, att[1] * c::kDegToRad, att[2] * c::kDegToRad);
  const double ts = a.tilt_sigma_deg * c::kDegToRad;
  prior.cov_tilt_rad2 = Mat3::Identity() * ts * ts;
  const vision::FixResult r = est.estimate(*img, Time::fromSeconds(a.exposure_s), prior);
  std::printf("frame       %s: %d features, %d landmarks in the window (%d tiles), %d matches, %d inliers\n",
              a.frame.c_str(), r.features, r.window_landmarks, r.tiles, r.matches, r.inliers);
  std::printf("outcome     %s\n", vision::toString(r.outcome));
  if (r.accepted()) {
    const Vec3 d = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, prior.lla);
    std::printf("fix         %.8f, %.8f deg, %.2f m; 1 sigma N %.2f m, E %.2f m, D %.2f m\n", r.fix.lat_rad * c::kRadToDeg,
                r.fix.lon_rad * c::kRadToDeg, r.fix.h_m, std::sqrt(r.fix.cov_ned_m2(0, 0)),
                std::sqrt(r.fix.cov_ned_m2(1, 1)), std::sqrt(r.fix.cov_ned_m2(2, 2)));
    std::printf("from prior  N %.2f m, E %.2f m, D %.2f m; reprojection rms %.2f px, tilt %.3f deg\n", d.x(), d.y(), d.z(),
                r.rms_px, r.tilt_deg);
  }
  std::printf("time        %.1f ms\n", r.processing_s * 1e3);
  if (!r.accepted()) throw CLI::RuntimeError(3);
}

// ---- reference / frame (simulated imagery) -----------------------------------

struct ReferenceArgs {
  std::string scenario, out, centre = "8000,5000", size = "2000,2000";
};

void reference(const ReferenceArgs& a) {
  const ScenarioImagery si = loadScenario(a.scenario);
  const auto ce = numbers("--centre", a.centre, 2), sz = numbers("--size", a.size, 2);
  if (!(sz[0] > 0.0 && sz[1] > 0.0)) fail("--size '" + a.size + "': both must be positive");
  const sim::RouteFrame& f = si.world->route.frame;
  double lat = 0.0, lon = 0.0;
  f.toLatLon(Vec2(ce[0], ce[1]), lat, lon);
  const vision::GeoReference& g = si.imagery->georef();
  const Vec2 px = g.toPixel(lat, lon);
  const double gsd = g.gsdAt(px.x(), px.y());
  const int cols = static_cast<int>(std::lround(sz[1] / gsd)), rows = static_cast<int>(std::lround(sz[0] / gsd));
  const int c0 = static_cast<int>(std::lround(px.x() - 0.5 * cols)), r0 = static_cast<int>(std::lround(px.y() - 0.5 * rows));
  const vision::TileGrid grid = si.imagery->grid();
  if (r0 < 0 || c0 < 0 || r0 + rows > grid.rows_px || c0 + cols > grid.cols_px)
    fail("--centre/--size: the window leaves the scenario's imagery (" + std::to_string(grid.rows_px * gsd / 1e3) + " x " +
         std::to_string(grid.cols_px * gsd / 1e3) + " km)");
  const vision::GrayImage img = si.imagery->region(r0, c0, rows, cols);
  // The window's georeference as a world file in degrees: the local grid is
  // affine in latitude and longitude, so this is exact.
  double la00, lo00, la10, lo10, la01, lo01;
  g.toLatLon(c0, r0, la00, lo00);
  g.toLatLon(c0 + 1, r0, la10, lo10);
  g.toLatLon(c0, r0 + 1, la01, lo01);
  const std::array<double, 6> wf{(lo10 - lo00) * c::kRadToDeg, (la10 - la00) * c::kRadToDeg,
                                 (lo01 - lo00) * c::kRadToDeg, (la01 - la00) * c::kRadToDeg,
                                 lo00 * c::kRadToDeg, la00 * c::kRadToDeg};
  auto wg = vision::GeoReference::worldLonLat(wf);
  if (!wg) fail(wg.error().message);
  wg->terrain_h_m = g.terrain_h_m;
  if (endsWith(a.out, ".h5") || endsWith(a.out, ".hdf5")) {
    if (auto w = io::writeReferenceH5(a.out, img, *wg); !w) fail(w.error().message);
  } else {
    if (auto w = vision::writeImageFile(a.out, img); !w) fail(w.error().message);
    const std::string ext = a.out.substr(a.out.rfind('.') + 1);
    const std::string wext = ext.size() >= 2 ? std::string(1, ext.front()) + ext.back() + "w" : ext + "w";
    const std::string wpath = a.out.substr(0, a.out.rfind('.') + 1) + wext;
    std::ofstream w(wpath);
    w.precision(17);
    for (double v : wf) w << v << "\n";
    if (!w) fail(wpath + ": cannot write the world file");
    std::printf("world file  %s\n", wpath.c_str());
  }
  std::printf("reference   %s: %d x %d pixels at %.3f m/pixel around N %.0f m, E %.0f m of the scenario origin\n",
              a.out.c_str(), cols, rows, gsd, ce[0], ce[1]);
  std::printf("centre      %.8f, %.8f deg\n", lat * c::kRadToDeg, lon * c::kRadToDeg);
}

struct FrameArgs {
  std::string scenario, out, at = "8000,5000,300", attitude = "0,0,0";
  long long index = 0;
};

void frame(const FrameArgs& a) {
  const ScenarioImagery si = loadScenario(a.scenario);
  const auto at = numbers("--at", a.at, 3), att = numbers("--attitude", a.attitude, 3);
  const sim::FrameRenderer& r = *si.world->camera;
  const vision::Camera* cam = &r.camera();
  ins::NavState x;
  si.world->route.frame.toLatLon(Vec2(at[0], at[1]), x.lla.lat_rad, x.lla.lon_rad);
  x.lla.h_m = at[2];
  x.q_n_b = Quat(geo::eulerToDcm(att[0] * c::kDegToRad, att[1] * c::kDegToRad, att[2] * c::kDegToRad));
  const sim::RenderedFrame fr = r.render(x, static_cast<std::uint64_t>(a.index));
  if (auto w = vision::writeImageFile(a.out, fr.image); !w) fail(w.error().message);
  const std::string cal = a.out.substr(0, a.out.rfind('.')) + ".yaml";
  if (auto w = vision::writeCalibration(cal, cam->intrinsics()); !w) fail(w.error().message);
  const Vec3& l = cam->mounting().l_b_c;
  std::printf("camera      %s (OpenCV calibration); lever arm %.3f,%.3f,%.3f m\n", cal.c_str(), l.x(), l.y(), l.z());
  std::printf("frame       %s: %d x %d, %.0f m over the terrain; land %.0f %%, forest %.0f %%, water %.0f %%, cloud %.0f %%\n",
              a.out.c_str(), fr.image.cols, fr.image.rows, fr.agl_m, 100 * fr.land_fraction, 100 * fr.forest_fraction,
              100 * fr.water_fraction, 100 * fr.cloud_fraction);
  std::printf("pose        %.8f, %.8f deg, %.2f m; roll %.3f, pitch %.3f, yaw %.3f deg\n", x.lla.lat_rad * c::kRadToDeg,
              x.lla.lon_rad * c::kRadToDeg, x.lla.h_m, att[0], att[1], att[2]);
}

}  // namespace

void addVision(CLI::App& app) {
  CLI::App* v = app.add_subcommand(
      "vision",
      "Vision aid tools: build a landmark database from georeferenced imagery, locate a camera frame\n"
      "in it, and export the simulator's reference imagery and camera frames.");
  v->require_subcommand(1);

  auto b = std::make_shared<BuildArgs>();
  CLI::App* bc = v->add_subcommand(
      "build-db",
      "Detect and describe landmarks in a georeferenced reference image, tile by tile, and write the\n"
      "landmark database (HDF5; docs/file-formats.md). The image is PNG, JPEG or TIFF with its world\n"
      "file beside it (.pgw/.jgw/.tfw or .wld; degrees of longitude/latitude, or UTM with --utm-zone),\n"
      "or magvis's HDF5 reference image.");
  bc->add_option("REF", b->ref, "Reference image")->required();
  bc->add_option("-o,--out", b->out, "Landmark database to write (.h5)")->required();
  bc->add_option("--detector", b->detector, "orb (default), akaze or sift");
  bc->add_option("--tile-px", b->tile_px, "Tile size [pixels] (default 512)")->check(CLI::Range(64, 8192));
  bc->add_option("--tile-features", b->tile_features, "Landmarks kept per tile (default 3000)")->check(CLI::Range(10, 100000));
  bc->add_option("--utm-zone", b->utm_zone, "The world file is in metres of this UTM zone (1..60)")->check(CLI::Range(1, 60));
  bc->add_flag("--south", b->south, "With --utm-zone: the southern hemisphere");
  bc->add_option("--terrain-height", b->terrain_h_m, "Flat terrain height above the ellipsoid [m] (default 0)");
  bc->callback([b] { buildDb(*b); });

  auto path = std::make_shared<std::string>();
  CLI::App* ic = v->add_subcommand("info", "Describe a landmark database.");
  ic->add_option("DB", *path, "Landmark database (.h5)")->required();
  ic->callback([path] { info(*path); });

  auto l = std::make_shared<LocateArgs>();
  CLI::App* lc = v->add_subcommand(
      "locate",
      "Compute a position fix from one camera frame: landmarks inside the search window around the\n"
      "prior (3 sigma + margin), ratio-test matching, PnP with RANSAC, the quality gates. Prints the\n"
      "fix and its covariance, or why it was declined (exit status 3).");
  lc->add_option("FRAME", l->frame, "Camera frame (PNG, JPEG, TIFF; converted to grey)")->required();
  lc->add_option("--db", l->db, "Landmark database (.h5)")->required();
  lc->add_option("--prior", l->prior, "Prior position LAT,LON,H [deg, deg, m above the ellipsoid]")->required();
  lc->add_option("--sigma", l->sigma_m, "Prior horizontal 1 sigma [m] (default 30)")->check(CLI::PositiveNumber);
  lc->add_option("--attitude", l->attitude, "Prior ROLL,PITCH,YAW [deg] (default 0,0,0)");
  lc->add_option("--tilt-sigma", l->tilt_sigma_deg, "Prior attitude 1 sigma [deg] (default 0.5)")->check(CLI::PositiveNumber);
  lc->add_option("--camera", l->camera, "OpenCV calibration file (YAML/XML); default: a pinhole of --hfov");
  lc->add_option("--hfov", l->hfov_deg, "Horizontal field of view without --camera [deg] (default 60)")->check(CLI::Range(1.0, 170.0));
  lc->add_option("--lever-arm", l->lever, "Camera lever arm X,Y,Z in body axes [m] (default 0,0,0)");
  lc->add_option("--mount", l->mount, "Camera ROLL,PITCH,YAW relative to straight down [deg] (default 0,0,0)");
  lc->callback([l] { locate(*l); });

  auto r = std::make_shared<ReferenceArgs>();
  CLI::App* rc = v->add_subcommand(
      "reference",
      "Export a window of a scenario's procedural reference imagery (the one the simulated camera sees)\n"
      "as PNG + world file (degrees) or as magvis HDF5 (.h5).");
  rc->add_option("SCENARIO", r->scenario, "Scenario file (default: the embedded default scenario)");
  rc->add_option("-o,--out", r->out, "Image to write (.png, .tif, .jpg or .h5)")->required();
  rc->add_option("--centre", r->centre, "Window centre N,E [m from the scenario origin] (default 8000,5000)");
  rc->add_option("--size", r->size, "Window size NORTH,EAST [m] (default 2000,2000)");
  rc->callback([r] { reference(*r); });

  auto f = std::make_shared<FrameArgs>();
  CLI::App* fc = v->add_subcommand(
      "frame", "Render the scenario's camera frame seen from a given pose (PNG), and write the camera's\n"
               "calibration beside it (FRAME.yaml, OpenCV layout) for `magvis vision locate --camera`.");
  fc->add_option("SCENARIO", f->scenario, "Scenario file (default: the embedded default scenario)");
  fc->add_option("-o,--out", f->out, "Frame to write (.png)")->required();
  fc->add_option("--at", f->at, "Aircraft N,E,H [m from the scenario origin; m above the ellipsoid] (default 8000,5000,300)");
  fc->add_option("--attitude", f->attitude, "ROLL,PITCH,YAW [deg] (default 0,0,0)");
  fc->add_option("--index", f->index, "Frame index (seeds its noise; default 0)")->check(CLI::NonNegativeNumber);
  fc->callback([f] { frame(*f); });
}

}  // namespace magvis::app
