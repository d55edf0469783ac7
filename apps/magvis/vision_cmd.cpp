// `magvis vision build-db | info | locate | reference | frame`: the vision
// aid's tools (session/vision_tools.hpp). build-db turns a georeferenced image
// into the landmark database (tiles of keypoints, descriptors and world
// positions); locate runs one camera frame through the fix pipeline against
// it; reference and frame export the simulator's procedural imagery and a
// rendered camera frame, so the tools can be tried without imagery of one's own.
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "magvis/config/scenario_file.hpp"
#include "magvis/session/vision_tools.hpp"
#include "subcommands.hpp"

namespace magvis::app {

extern const char* const kDefaultScenarioYaml;  // generated from scenarios/default.yaml

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("vision", msg); }

template <class T>
T orFail(Result<T> r) {
  if (!r) fail(r.error().message);
  return std::move(*r);
}

Vec3 vec3(const std::string& option, const std::string& text) {
  const auto v = orFail(session::parseNumbers(option, text, 3));
  return Vec3(v[0], v[1], v[2]);
}

// The scenario file, or the embedded default.
sim::Scenario scenario(const std::string& path) {
  return orFail(path.empty() ? config::parseScenario(kDefaultScenarioYaml, "scenarios/default.yaml (embedded)")
                             : config::readScenario(path));
}

struct LocateArgs {
  session::LocateRequest r;
  std::string prior, attitude = "0,0,0", lever = "0,0,0", mount = "0,0,0";
};

void locate(LocateArgs a) {
  const Vec3 p = vec3("--prior", a.prior);
  a.r.prior_lat_deg = p.x();
  a.r.prior_lon_deg = p.y();
  a.r.prior_h_m = p.z();
  a.r.attitude_deg = vec3("--attitude", a.attitude);
  a.r.lever_arm_m = vec3("--lever-arm", a.lever);
  a.r.mount_deg = vec3("--mount", a.mount);
  const session::LocateReport r = orFail(session::locateFrame(a.r));
  std::fputs(session::text(r).c_str(), stdout);
  if (!r.result.accepted()) throw CLI::RuntimeError(3);
}

struct SimArgs {
  std::string scenario, out, centre = "8000,5000", size = "2000,2000", at = "8000,5000,300", attitude = "0,0,0";
  long long index = 0;
};

void reference(const SimArgs& a) {
  session::ReferenceRequest r;
  r.scenario = scenario(a.scenario);
  const auto ce = orFail(session::parseNumbers("--centre", a.centre, 2));
  const auto sz = orFail(session::parseNumbers("--size", a.size, 2));
  if (!(sz[0] > 0.0 && sz[1] > 0.0)) fail("--size '" + a.size + "': both must be positive");
  if (!a.scenario.empty()) r.scenario_name = a.scenario;
  r.out = a.out;
  r.centre_ne_m = Vec2(ce[0], ce[1]);
  r.size_ne_m = Vec2(sz[0], sz[1]);
  std::fputs(session::text(orFail(session::exportReference(r))).c_str(), stdout);
}

void frame(const SimArgs& a) {
  session::FrameRequest r;
  r.scenario = scenario(a.scenario);
  r.at_neh_m = vec3("--at", a.at);
  r.attitude_deg = vec3("--attitude", a.attitude);
  if (!a.scenario.empty()) r.scenario_name = a.scenario;
  r.out = a.out;
  r.index = static_cast<std::uint64_t>(a.index);
  std::fputs(session::text(orFail(session::renderFrame(r))).c_str(), stdout);
}

}  // namespace

void addVision(CLI::App& app) {
  CLI::App* v = app.add_subcommand(
      "vision", "Vision aid tools: build a landmark database from georeferenced imagery, locate a camera frame\n"
                "in it, and export the simulator's reference imagery and camera frames.");
  v->require_subcommand(1);

  auto b = std::make_shared<session::BuildDbRequest>();
  CLI::App* bc = v->add_subcommand(
      "build-db", "Detect and describe landmarks in a georeferenced reference image, tile by tile, and write the\n"
                  "landmark database (HDF5; docs/file-formats.md) with the image's pixels in tiles beside them\n"
                  "(what the area correlator of `locate` reads). The image is a GeoTIFF orthophoto (8-bit grey\n"
                  "or RGB, in any CRS GDAL knows: WGS 84 longitude/latitude, UTM, Web Mercator, ...; read window by\n"
                  "window, never whole), PNG, JPEG or TIFF with its world file beside it (.pgw/.jgw/.tfw or .wld;\n"
                  "degrees of longitude/latitude, or UTM with --utm-zone), or magvis's HDF5 reference image.");
  bc->add_option("REF", b->reference, "Reference image")->required();
  bc->add_option("-o,--out", b->out, "Landmark database to write (.h5)")->required();
  bc->add_option("--detector", b->detector, "orb (default), akaze or sift");
  bc->add_option("--tile-px", b->tile_px, "Tile size [pixels] (default 512)")->check(CLI::Range(64, 8192));
  bc->add_option("--tile-features", b->tile_features, "Landmarks kept per tile (default 3000)")
      ->check(CLI::Range(10, 100000));
  bc->add_option("--utm-zone", b->utm_zone,
                 "The world file is in metres of this UTM zone (1..60); a GeoTIFF's own CRS needs none")
      ->check(CLI::Range(1, 60));
  bc->add_flag("--south", b->south, "With --utm-zone: the southern hemisphere");
  bc->add_option("--terrain-height", b->terrain_h_m, "Flat terrain height above the ellipsoid [m] (default 0)");
  auto no_pixels = std::make_shared<bool>(false);
  bc->add_flag("--no-pixels", *no_pixels,
               "Leave the reference's pixels out of the database (landmarks only; `locate` then reads the image\n"
               "itself, or --reference, for the area correlator)");
  bc->callback([b, no_pixels] {
    b->pixels = !*no_pixels;
    std::fputs(session::text(orFail(session::buildLandmarkDb(*b))).c_str(), stdout);
  });

  auto path = std::make_shared<std::string>();
  CLI::App* ic = v->add_subcommand("info", "Describe a landmark database.");
  ic->add_option("DB", *path, "Landmark database (.h5)")->required();
  ic->callback([path] { std::fputs(session::text(orFail(session::describeLandmarkDb(*path))).c_str(), stdout); });

  auto l = std::make_shared<LocateArgs>();
  CLI::App* lc = v->add_subcommand(
      "locate", "Compute a position fix from one camera frame, with both matchers: the frame orthorectified\n"
                "with the prior pose and found in the reference image by orientation correlation, and when\n"
                "that is refused, landmarks inside the search window around the prior (3 sigma + margin),\n"
                "ratio-test matching, PnP with RANSAC, the quality gates. Prints the fix and its covariance,\n"
                "each matcher's outcome, or why it was declined (exit status 3).");
  lc->add_option("FRAME", l->r.frame, "Camera frame (PNG, JPEG, TIFF; converted to grey)")->required();
  lc->add_option("--db", l->r.db, "Landmark database (.h5)")->required();
  lc->add_option("--prior", l->prior, "Prior position LAT,LON,H [deg, deg, m above the ellipsoid]")->required();
  lc->add_option("--sigma", l->r.sigma_m, "Prior horizontal 1 sigma [m] (default 30)")->check(CLI::PositiveNumber);
  lc->add_option("--attitude", l->attitude, "Prior ROLL,PITCH,YAW [deg] (default 0,0,0)");
  lc->add_option("--tilt-sigma", l->r.tilt_sigma_deg, "Prior attitude 1 sigma [deg] (default 0.5)")
      ->check(CLI::PositiveNumber);
  lc->add_option("--camera", l->r.camera, "OpenCV calibration file (YAML/XML); default: a pinhole of --hfov");
  lc->add_option("--hfov", l->r.hfov_deg, "Horizontal field of view without --camera [deg] (default 60)")
      ->check(CLI::Range(1.0, 170.0));
  lc->add_option("--lever-arm", l->lever, "Camera lever arm X,Y,Z in body axes [m] (default 0,0,0)");
  lc->add_option("--mount", l->mount, "Camera ROLL,PITCH,YAW relative to straight down [deg] (default 0,0,0)");
  lc->add_option("--matcher", l->r.matcher,
                 "features (landmark PnP), correlation (the frame orthorectified and correlated with the\n"
                 "reference's pixels), or combined: correlation, then PnP when its gates refuse (default)")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, vision::Matcher>{{"features", vision::Matcher::kFeatures},
                                                                         {"correlation", vision::Matcher::kCorrelation},
                                                                         {"combined", vision::Matcher::kCombined}}));
  lc->add_option("--reference", l->r.reference,
                 "The reference image the correlator reads (default: the pixels stored in the database; for one\n"
                 "built with --no-pixels, the image it was built from when it is there; without either the PnP\n"
                 "alone locates the frame)");
  lc->callback([l] { locate(*l); });

  auto r = std::make_shared<SimArgs>();
  CLI::App* rc = v->add_subcommand(
      "reference", "Export a window of a scenario's procedural reference imagery (the one the simulated camera sees)\n"
                   "as PNG + world file (degrees) or as magvis HDF5 (.h5).");
  rc->add_option("SCENARIO", r->scenario, "Scenario file (default: the embedded default scenario)");
  rc->add_option("-o,--out", r->out, "Image to write (.png, .tif, .jpg or .h5)")->required();
  rc->add_option("--centre", r->centre, "Window centre N,E [m from the scenario origin] (default 8000,5000)");
  rc->add_option("--size", r->size, "Window size NORTH,EAST [m] (default 2000,2000)");
  rc->callback([r] { reference(*r); });

  auto f = std::make_shared<SimArgs>();
  CLI::App* fc = v->add_subcommand(
      "frame", "Render the scenario's camera frame seen from a given pose (PNG), and write the camera's\n"
               "calibration beside it (FRAME.yaml, OpenCV layout) for `magvis vision locate --camera`.");
  fc->add_option("SCENARIO", f->scenario, "Scenario file (default: the embedded default scenario)");
  fc->add_option("-o,--out", f->out, "Frame to write (.png)")->required();
  fc->add_option("--at", f->at,
                 "Aircraft N,E,H [m from the scenario origin; m above the ellipsoid] (default 8000,5000,300)");
  fc->add_option("--attitude", f->attitude, "ROLL,PITCH,YAW [deg] (default 0,0,0)");
  fc->add_option("--index", f->index, "Frame index (seeds its noise; default 0)")->check(CLI::NonNegativeNumber);
  fc->callback([f] { frame(*f); });
}

}  // namespace magvis::app
