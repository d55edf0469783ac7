#include "magvis/session/vision_tools.hpp"

#include <optional>

#include "magvis/sim/magnetic_world.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <algorithm>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <memory>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/vision/vision_files.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/session/summary.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "magvis/sim/reference_imagery.hpp"
#include "magvis/vision/camera.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::session {

namespace {

namespace c = magvis::constants;

bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// The scenario's world with its camera: terrain (land cover, clouds) and the procedural imagery.
Result<sim::SimulationWorld> imageryWorld(sim::Scenario s, const std::string& name) {
  std::optional<mag::Map> map;
  std::shared_ptr<const sim::CrustalTruth> truth;
  std::string source = s.map.file;
  if (s.map.file.empty()) {
    auto mw = sim::buildMagneticWorld(s);
    if (!mw) return Error{name + ": " + mw.error().message};
    map.emplace(std::move(mw->map));
    truth = mw->truth;
    source = mw->source;
  } else {
    auto m = io::readMap(s.map.file);
    if (!m) return Error{name + ": map: " + m.error().message};
    map.emplace(std::move(*m));
  }
  std::string warning;
  auto field = mag::loadMainField(s.main_field, &warning);
  if (!field) return Error{name + ": main_field: " + field.error().message};
  s.camera.enabled = true;  // build the camera and its imagery even if the flight would not use them
  auto w = sim::buildWorld(s, *map, *field, source, truth);
  if (!w) return Error{name + ": " + w.error().message};
  return std::move(*w);
}

}  // namespace

Result<std::vector<double>> parseNumbers(const std::string& option, const std::string& text, std::size_t n) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = text.find(',', pos);
    const std::string tok = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    char* stop = nullptr;
    const double x = std::strtod(tok.c_str(), &stop);
    if (tok.empty() || *stop != '\0' || !std::isfinite(x))
      return Error{option + " '" + text + "': '" + tok + "' is not a number"};
    v.push_back(x);
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  if (v.size() != n)
    return Error{option + " '" + text + "': expected " + std::to_string(n) + " comma-separated numbers"};
  return v;
}

// ---- build-db / info ---------------------------------------------------------

Result<BuildDbReport> buildLandmarkDb(const BuildDbRequest& a) {
  auto kind = vision::detectorFromString(a.detector);
  if (!kind) return Error{"--detector: " + kind.error().message};
  auto ref = vision::readReference(a.reference, a.tile_px, a.utm_zone, !a.south, a.terrain_h_m);
  if (!ref) return ref.error();
  vision::DetectorOptions o;
  o.kind = *kind;
  o.tile_features = a.tile_features;
  const vision::TileGrid g = (*ref)->grid();
  vision::LandmarkDatabase db;
  db.grid = g;
  db.georef = (*ref)->georef();
  db.detector = o;
  db.source = a.reference;
  BuildDbReport r;
  const auto t0 = std::chrono::steady_clock::now();
  for (int tr = 0; tr < g.tileRows(); ++tr)
    for (int tc = 0; tc < g.tileCols(); ++tc) {
      vision::LandmarkTile t = vision::buildTile(**ref, tr, tc, o);
      if (t.landmarks.empty()) ++r.empty_tiles;
      r.landmarks += t.landmarks.size();
      db.tiles.push_back(std::move(t));
    }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (auto st = (*ref)->status(); !st) return st.error();  // a window that could not be read: no database
  if (auto w = vision::writeLandmarks(a.out, db, a.pixels ? ref->get() : nullptr); !w) {
    std::error_code ec;
    std::filesystem::remove(a.out, ec);  // no half-written database left behind
    return w.error();
  }
  r.pixels = a.pixels;
  {
    std::error_code ec;
    const auto n = std::filesystem::file_size(a.out, ec);
    r.bytes = ec ? 0 : n;
  }
  r.reference = a.reference;
  r.source = (*ref)->describe();
  r.out = a.out;
  r.grid = g;
  r.gsd_m = db.georef.gsdAt(0.5 * g.cols_px, 0.5 * g.rows_px);
  r.detector = o.kind;
  r.tiles = db.tiles.size();
  return r;
}

std::string text(const BuildDbReport& r) {
  const vision::TileGrid& g = r.grid;
  return format("reference   %s: %d x %d pixels, %.3f m/pixel\n", r.reference.c_str(), g.cols_px, g.rows_px, r.gsd_m) +
         (r.source.empty() ? std::string() : format("            %s\n", r.source.c_str())) +
         format("tiles       %d x %d of %d pixels (%zu without landmarks)\n", g.tileRows(), g.tileCols(), g.tile_px,
                r.empty_tiles) +
         format("landmarks   %zu (%s), %.1f per tile\n", r.landmarks, vision::toString(r.detector),
                r.tiles == 0 ? 0.0 : static_cast<double>(r.landmarks) / static_cast<double>(r.tiles)) +
         format("pixels      %s\n", r.pixels ? "stored, tile by tile (for the area correlator)"
                                             : "not stored (--no-pixels: the correlator reads the image itself)") +
         format("built in    %.2f s; wrote %s (%.1f MB)\n", r.seconds, r.out.c_str(),
                static_cast<double>(r.bytes) / 1e6);
}

Result<LandmarkDbInfo> describeLandmarkDb(const std::string& path) {
  auto db = vision::readLandmarks(path);
  if (!db) return db.error();
  LandmarkDbInfo i;
  i.path = path;
  i.source = db->source;
  i.grid = db->grid;
  for (const auto& t : db->tiles) i.landmarks += t.landmarks.size();
  i.tiles = db->tiles.size();
  const vision::TileGrid& g = db->grid;
  double la0, lo0, la1, lo1;
  db->georef.toLatLon(-0.5, -0.5, la0, lo0);
  db->georef.toLatLon(g.cols_px - 0.5, g.rows_px - 0.5, la1, lo1);
  i.nw_lat_deg = la0 * c::kRadToDeg;
  i.nw_lon_deg = lo0 * c::kRadToDeg;
  i.se_lat_deg = la1 * c::kRadToDeg;
  i.se_lon_deg = lo1 * c::kRadToDeg;
  i.gsd_m = db->georef.gsdAt(0.5 * g.cols_px, 0.5 * g.rows_px);
  i.terrain_h_m = db->georef.terrain_h_m;
  i.detector = db->detector.kind;
  i.pixels = db->has_pixels;
  const vision::GeoReference& geo = db->georef;
  if (!geo.dem_h_m.empty()) {
    i.dem_rows = geo.dem_rows;
    i.dem_cols = geo.dem_cols;
    i.dem_step = geo.dem_step;
    const auto [lo, hi] = std::minmax_element(geo.dem_h_m.begin(), geo.dem_h_m.end());
    i.dem_min_m = *lo;
    i.dem_max_m = *hi;
  }
  return i;
}

std::string text(const LandmarkDbInfo& i) {
  const vision::TileGrid& g = i.grid;
  return format("database    %s (from %s)\n", i.path.c_str(), i.source.c_str()) +
         format("reference   %d x %d pixels, %.3f m/pixel, ", g.cols_px, g.rows_px, i.gsd_m) +
         (i.dem_step == 0 ? format("terrain at %.1f m\n", i.terrain_h_m)
                          : format("terrain from a DEM of %d x %d posts every %d pixels, %.1f .. %.1f m\n", i.dem_cols,
                                   i.dem_rows, i.dem_step, i.dem_min_m, i.dem_max_m)) +
         format("corners     %.6f, %.6f deg (north-west) .. %.6f, %.6f deg (south-east)\n", i.nw_lat_deg, i.nw_lon_deg,
                i.se_lat_deg, i.se_lon_deg) +
         format("tiles       %zu of %d x %d, %d pixels\n", i.tiles, g.tileRows(), g.tileCols(), g.tile_px) +
         format("landmarks   %zu (%s)\n", i.landmarks, vision::toString(i.detector)) +
         format("pixels      %s\n", i.pixels ? "stored (the area correlator reads them)" : "not stored");
}

// ---- locate -------------------------------------------------------------------

Result<LocateReport> locateFrame(const LocateRequest& a) {
  if (!(std::abs(a.exposure_s) <= 1e9))
    return Error{"--exposure " + std::to_string(a.exposure_s) + ": expected a time in seconds within ±1e9 s"};
  // The prior before any work: a position on the globe off the poles, a height, positive sigmas.
  if (!(std::abs(a.prior_lat_deg) < 90.0) || !(std::abs(a.prior_lon_deg) <= 360.0) ||
      !(a.prior_h_m >= -1e4 && a.prior_h_m <= 1e5))
    return Error{format("--prior %g,%g,%g: expected a latitude within ±90 deg (the poles excluded), a longitude within "
                        "±360 deg and a height of -10 km .. 100 km",
                        a.prior_lat_deg, a.prior_lon_deg, a.prior_h_m)};
  if (!(a.sigma_m > 0.0 && std::isfinite(a.sigma_m)))
    return Error{format("--sigma %g: expected a finite prior 1 sigma > 0 m", a.sigma_m)};
  if (!(a.tilt_sigma_deg >= 0.0 && a.tilt_sigma_deg <= 180.0))
    return Error{format("--tilt-sigma %g: expected 0 .. 180 deg", a.tilt_sigma_deg)};
  if (!a.attitude_deg.allFinite())
    return Error{format("--attitude %g,%g,%g: expected finite angles", a.attitude_deg.x(), a.attitude_deg.y(),
                        a.attitude_deg.z())};
  auto img = vision::readImageFile(a.frame);
  if (!img) return img.error();
  if (img->cols < kMinFramePx || img->rows < kMinFramePx)
    return Error{a.frame + ": the frame is " + std::to_string(img->cols) + " x " + std::to_string(img->rows) +
                 " pixels; the matcher needs at least " + std::to_string(kMinFramePx) + " x " +
                 std::to_string(kMinFramePx) + " (ORB ignores 31 pixels at each edge of each pyramid level)"};
  auto db = vision::readLandmarks(a.db);
  if (!db) return db.error();
  vision::Intrinsics k;
  if (!a.camera.empty()) {
    auto kk = vision::readCalibration(a.camera);
    if (!kk) return kk.error();
    k = *kk;
  } else {
    k = vision::pinhole(img->cols, img->rows, a.hfov_deg);
  }
  if (k.width != img->cols || k.height != img->rows)
    return Error{a.frame + ": the frame is " + std::to_string(img->cols) + " x " + std::to_string(img->rows) +
                 " pixels, the camera " + std::to_string(k.width) + " x " + std::to_string(k.height)};
  const Vec3& m = a.mount_deg;
  vision::Camera cam(k, vision::downwardMount(a.lever_arm_m, m.x(), m.y(), m.z()));
  // The reference pixels for the correlator: --reference; else the database's
  // own; else, for a database built without them, its source image when it is there.
  std::shared_ptr<const vision::ReferenceImagery> pixels;
  std::string ref_path = a.reference;
  if (ref_path.empty() && a.matcher != vision::Matcher::kFeatures) {
    if (db->has_pixels) {
      auto p = vision::readLandmarkPixels(a.db, *db);
      if (!p) return p.error();
      pixels = std::move(*p);
    } else if (!db->source.empty()) {
      namespace fs = std::filesystem;
      fs::path src(db->source);
      if (src.is_relative() && !fs::exists(src)) src = fs::path(a.db).parent_path() / src;
      std::error_code ec;
      if (fs::is_regular_file(src, ec)) ref_path = src.string();
    }
  }
  if (!ref_path.empty()) {
    const bool utm = db->georef.kind() == vision::GeoKind::kWorldUtm;
    auto ref = vision::readReference(ref_path, db->grid.tile_px, utm ? db->georef.utm_zone : 0,
                                     utm ? db->georef.utm_north : true, db->georef.terrain_h_m);
    if (!ref) return Error{"--reference: " + ref.error().message};
    const vision::TileGrid g = (*ref)->grid();
    if (g.rows_px != db->grid.rows_px || g.cols_px != db->grid.cols_px)
      return Error{ref_path + ": the reference image is " + std::to_string(g.cols_px) + " x " +
                   std::to_string(g.rows_px) + " pixels, the database's " + std::to_string(db->grid.cols_px) + " x " +
                   std::to_string(db->grid.rows_px) + " (" + a.db + "): not the image it was built from"};
    pixels = std::move(*ref);
  }
  auto store = std::make_shared<const vision::LandmarkStore>(db->grid, db->georef, db->detector, std::move(db->tiles),
                                                             pixels);
  vision::FixOptions fo;
  fo.detector.kind = db->detector.kind;
  fo.matcher = a.matcher;
  vision::FixEstimator est(cam, store, fo);
  vision::PosePrior prior;
  prior.lla = geo::Lla{a.prior_lat_deg * c::kDegToRad, a.prior_lon_deg * c::kDegToRad, a.prior_h_m};
  prior.cov_ned_m2 = Mat3::Identity() * a.sigma_m * a.sigma_m;
  prior.cov_ned_m2(2, 2) = 10.0 * 10.0;
  const Vec3 att = a.attitude_deg * c::kDegToRad;
  prior.C_n_b = geo::eulerToDcm(att.x(), att.y(), att.z());
  const double ts = a.tilt_sigma_deg * c::kDegToRad;
  prior.cov_tilt_rad2 = Mat3::Identity() * ts * ts;
  LocateReport r;
  r.frame = a.frame;
  r.reference = !pixels ? "" : ref_path.empty() ? a.db + " (its pixels)" : ref_path;
  r.prior = prior.lla;
  r.result = est.estimate(*img, Time::fromSeconds(a.exposure_s), prior);
  return r;
}

std::string text(const LocateReport& rep) {
  const vision::FixResult& r = rep.result;
  std::string s = (r.pnp_outcome == vision::FixOutcome::kNotTried
                       ? format("frame       %s\n", rep.frame.c_str())
                       : format("frame       %s: %d features, %d landmarks in the window (%d tiles), %d matches, %d "
                                "inliers\n",
                                rep.frame.c_str(), r.features, r.window_landmarks, r.tiles, r.matches, r.inliers)) +
                  format("outcome     %s\n", vision::toString(r.outcome)) +
                  format("matchers    correlation %s (peak %.2f, peak-to-sidelobe %.1f; reference %s), pnp %s; "
                         "fix by %s\n",
                         vision::toString(r.corr_outcome), r.corr_peak, r.corr_psr,
                         rep.reference.empty() ? "none" : rep.reference.c_str(), vision::toString(r.pnp_outcome),
                         vision::toString(r.method));
  if (r.accepted()) {
    const Vec3 d = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, rep.prior);
    if (r.fix.has_height)
      s += format("fix         %.8f, %.8f deg, %.2f m; 1 sigma N %.2f m, E %.2f m, D %.2f m\n",
                  r.fix.lat_rad * c::kRadToDeg, r.fix.lon_rad * c::kRadToDeg, r.fix.h_m,
                  std::sqrt(r.fix.cov_ned_m2(0, 0)), std::sqrt(r.fix.cov_ned_m2(1, 1)),
                  std::sqrt(r.fix.cov_ned_m2(2, 2)));
    else
      s += format("fix         %.8f, %.8f deg (horizontal); 1 sigma N %.2f m, E %.2f m\n", r.fix.lat_rad * c::kRadToDeg,
                  r.fix.lon_rad * c::kRadToDeg, std::sqrt(r.fix.cov_ned_m2(0, 0)), std::sqrt(r.fix.cov_ned_m2(1, 1)));
    s += format("from prior  N %.2f m, E %.2f m, D %.2f m; reprojection rms %.2f px, tilt %.3f deg\n", d.x(), d.y(),
                d.z(), r.rms_px, r.tilt_deg);
  }
  return s + format("time        %.1f ms\n", r.processing_s * 1e3);
}

// ---- reference / frame ------------------------------------------------------------

Result<ReferenceReport> exportReference(const ReferenceRequest& a) {
  auto world = imageryWorld(a.scenario, a.scenario_name);
  if (!world) return world.error();
  const std::shared_ptr<const sim::ProceduralImagery> imagery = world->reference;
  ReferenceReport rep;
  rep.out = a.out;
  rep.centre_ne_m = a.centre_ne_m;
  double lat = 0.0, lon = 0.0;
  world->route.frame.toLatLon(a.centre_ne_m, lat, lon);
  rep.centre_lat_deg = lat * c::kRadToDeg;
  rep.centre_lon_deg = lon * c::kRadToDeg;
  const vision::GeoReference& g = imagery->georef();
  const Vec2 px = g.toPixel(lat, lon);
  const double gsd = g.gsdAt(px.x(), px.y());
  const int cols = static_cast<int>(std::lround(a.size_ne_m.y() / gsd));
  const int rows = static_cast<int>(std::lround(a.size_ne_m.x() / gsd));
  const int c0 = static_cast<int>(std::lround(px.x() - 0.5 * cols)),
            r0 = static_cast<int>(std::lround(px.y() - 0.5 * rows));
  const vision::TileGrid grid = imagery->grid();
  if (r0 < 0 || c0 < 0 || r0 + rows > grid.rows_px || c0 + cols > grid.cols_px)
    return Error{"--centre/--size: the window leaves the scenario's imagery (" +
                 std::to_string(grid.rows_px * gsd / 1e3) + " x " + std::to_string(grid.cols_px * gsd / 1e3) + " km)"};
  rep.cols = cols;
  rep.rows = rows;
  rep.gsd_m = gsd;
  const vision::GrayImage img = imagery->region(r0, c0, rows, cols);
  // The window's georeference as a world file in degrees: the local grid is
  // affine in latitude and longitude, so this is exact.
  double la00, lo00, la10, lo10, la01, lo01;
  g.toLatLon(c0, r0, la00, lo00);
  g.toLatLon(c0 + 1, r0, la10, lo10);
  g.toLatLon(c0, r0 + 1, la01, lo01);
  const std::array<double, 6> wf{(lo10 - lo00) * c::kRadToDeg, (la10 - la00) * c::kRadToDeg,
                                 (lo01 - lo00) * c::kRadToDeg, (la01 - la00) * c::kRadToDeg,
                                 lo00 * c::kRadToDeg,          la00 * c::kRadToDeg};
  auto wg = vision::GeoReference::worldLonLat(wf);
  if (!wg) return wg.error();
  wg->terrain_h_m = g.terrain_h_m;
  // The relief (imagery.relief): the window's DEM at the imagery's own step.
  if (!g.dem_h_m.empty()) {
    wg->dem_step = g.dem_step;
    wg->dem_rows = rows / g.dem_step + 2;
    wg->dem_cols = cols / g.dem_step + 2;
    wg->dem_h_m.resize(static_cast<std::size_t>(wg->dem_rows) * static_cast<std::size_t>(wg->dem_cols));
    for (int i = 0; i < wg->dem_rows; ++i)
      for (int j = 0; j < wg->dem_cols; ++j)
        wg->dem_h_m[static_cast<std::size_t>(i) * static_cast<std::size_t>(wg->dem_cols) +
                    static_cast<std::size_t>(j)] = static_cast<float>(g.heightAt(c0 + j * g.dem_step,
                                                                                 r0 + i * g.dem_step));
    rep.dem = true;
  }
  if (endsWith(a.out, ".h5") || endsWith(a.out, ".hdf5")) {
    if (auto w = vision::writeReferenceH5(a.out, img, *wg); !w) return w.error();
    return rep;
  }
  rep.dem_dropped = rep.dem;
  rep.dem = false;
  if (auto w = vision::writeImageFile(a.out, img); !w) return w.error();
  const std::string ext = a.out.substr(a.out.rfind('.') + 1);
  const std::string wext = ext.size() >= 2 ? std::string(1, ext.front()) + ext.back() + "w" : ext + "w";
  rep.world_file = a.out.substr(0, a.out.rfind('.') + 1) + wext;
  std::ofstream w(rep.world_file);
  w.precision(17);
  for (double v : wf) w << v << "\n";
  if (!w) return Error{rep.world_file + ": cannot write the world file"};
  return rep;
}

std::string text(const ReferenceReport& r) {
  return (r.world_file.empty() ? std::string() : format("world file  %s\n", r.world_file.c_str())) +
         format("reference   %s: %d x %d pixels at %.3f m/pixel around N %.0f m, E %.0f m of the scenario origin\n",
                r.out.c_str(), r.cols, r.rows, r.gsd_m, r.centre_ne_m.x(), r.centre_ne_m.y()) +
         format("centre      %.8f, %.8f deg\n", r.centre_lat_deg, r.centre_lon_deg) +
         (r.dem ? "relief      the window's DEM is in the file\n" : "") +
         (r.dem_dropped ? "relief      not written: a world file holds no DEM (the image reads as flat ground); "
                          "export .h5 to keep it\n"
                        : "");
}

Result<FrameReport> renderFrame(const FrameRequest& a) {
  auto world = imageryWorld(a.scenario, a.scenario_name);
  if (!world) return world.error();
  const sim::FrameRenderer& renderer = *world->camera;
  const vision::Camera& cam = renderer.camera();
  ins::NavState x;
  world->route.frame.toLatLon(a.at_neh_m.head<2>(), x.lla.lat_rad, x.lla.lon_rad);
  x.lla.h_m = a.at_neh_m.z();
  const Vec3 att = a.attitude_deg * c::kDegToRad;
  x.q_n_b = Quat(geo::eulerToDcm(att.x(), att.y(), att.z()));
  const sim::RenderedFrame fr = renderer.render(x, a.index);
  if (auto w = vision::writeImageFile(a.out, fr.image); !w) return w.error();
  FrameReport r;
  r.out = a.out;
  r.calibration = a.out.substr(0, a.out.rfind('.')) + ".yaml";
  if (auto w = vision::writeCalibration(r.calibration, cam.intrinsics()); !w) return w.error();
  r.cols = fr.image.cols;
  r.rows = fr.image.rows;
  r.agl_m = fr.agl_m;
  r.land_fraction = fr.land_fraction;
  r.forest_fraction = fr.forest_fraction;
  r.water_fraction = fr.water_fraction;
  r.cloud_fraction = fr.cloud_fraction;
  r.lever_arm_m = cam.mounting().l_b_c;
  r.pose = x.lla;
  r.attitude_deg = a.attitude_deg;
  return r;
}

std::string text(const FrameReport& r) {
  const Vec3& l = r.lever_arm_m;
  return format("camera      %s (OpenCV calibration); lever arm %.3f,%.3f,%.3f m\n", r.calibration.c_str(), l.x(),
                l.y(), l.z()) +
         format("frame       %s: %d x %d, %.0f m over the terrain; land %.0f %%, forest %.0f %%, water %.0f %%, cloud "
                "%.0f %%\n",
                r.out.c_str(), r.cols, r.rows, r.agl_m, 100 * r.land_fraction, 100 * r.forest_fraction,
                100 * r.water_fraction, 100 * r.cloud_fraction) +
         format("pose        %.8f, %.8f deg, %.2f m; roll %.3f, pitch %.3f, yaw %.3f deg\n",
                r.pose.lat_rad * c::kRadToDeg, r.pose.lon_rad * c::kRadToDeg, r.pose.h_m, r.attitude_deg.x(),
                r.attitude_deg.y(), r.attitude_deg.z());
}

}  // namespace magvis::session
