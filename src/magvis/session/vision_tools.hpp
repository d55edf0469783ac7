#pragma once
// The vision aid's tools (`magvis vision build-db | info | locate | reference |
// frame`) as library calls: build the landmark database of a georeferenced
// image, describe one, locate a camera frame against one, and export the
// simulator's procedural reference imagery and a rendered camera frame. Each
// returns what it did (and text() its printout); none prints or exits.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/scenario.hpp"
#include "magvis/vision/fix_estimator.hpp"
#include "magvis/vision/landmarks.hpp"

namespace magvis::session {

/// "a,b,c" -> exactly n finite numbers; the error names `option` and the text.
Result<std::vector<double>> parseNumbers(const std::string& option, const std::string& text, std::size_t n);

// ---- build-db / info ---------------------------------------------------------

struct BuildDbRequest {
  std::string reference;  ///< georeferenced image (GeoTIFF, PNG/JPEG/TIFF + world file, or magvis HDF5)
  std::string out;        ///< landmark database to write (.h5)
  std::string detector = "orb";
  int tile_px = 512, tile_features = 3000;
  int utm_zone = 0;    ///< the world file is in metres of this UTM zone (0: degrees; a GeoTIFF: its own CRS)
  bool south = false;  ///< with utm_zone: the southern hemisphere
  double terrain_h_m = 0.0;
  /// Store the reference's pixels in the database too (what the area
  /// correlator reads); false: the landmarks alone (the PnP's), smaller.
  bool pixels = true;
};

struct BuildDbReport {
  std::string reference, out;
  std::string source;  ///< the reference's format, CRS and bands, when it says (a GeoTIFF)
  vision::TileGrid grid;
  double gsd_m = 0.0;  ///< at the image centre [m/pixel]
  vision::DetectorKind detector = vision::DetectorKind::kOrb;
  std::size_t tiles = 0, empty_tiles = 0, landmarks = 0;
  double seconds = 0.0;      ///< time the tiles took to build
  bool pixels = false;       ///< the reference's pixels were stored
  std::uintmax_t bytes = 0;  ///< the database file's size
};

/// Detects and describes landmarks tile by tile and writes the database.
Result<BuildDbReport> buildLandmarkDb(const BuildDbRequest& r);
std::string text(const BuildDbReport& r);

struct LandmarkDbInfo {
  std::string path, source;
  vision::TileGrid grid;
  double gsd_m = 0.0, terrain_h_m = 0.0;
  double nw_lat_deg = 0.0, nw_lon_deg = 0.0, se_lat_deg = 0.0, se_lon_deg = 0.0;  ///< outer pixel corners
  vision::DetectorKind detector = vision::DetectorKind::kOrb;
  std::size_t tiles = 0, landmarks = 0;
  bool pixels = false;                           ///< the database holds the reference's pixels
  int dem_rows = 0, dem_cols = 0, dem_step = 0;  ///< its DEM's posts (0: flat terrain at terrain_h_m)
  double dem_min_m = 0.0, dem_max_m = 0.0;
};

Result<LandmarkDbInfo> describeLandmarkDb(const std::string& path);
std::string text(const LandmarkDbInfo& i);

// ---- locate -------------------------------------------------------------------

/// The smallest frame locateFrame takes [pixels a side] (the estimator's).
constexpr int kMinFramePx = vision::kMinFramePx;

struct LocateRequest {
  std::string frame;   ///< camera frame (PNG, JPEG, TIFF; converted to grey)
  std::string db;      ///< landmark database
  std::string camera;  ///< OpenCV calibration file; empty: a pinhole of hfov_deg
  double hfov_deg = 60.0;
  double prior_lat_deg = 0.0, prior_lon_deg = 0.0, prior_h_m = 0.0;
  double sigma_m = 30.0;             ///< prior horizontal 1 sigma (vertical: 10 m)
  Vec3 attitude_deg = Vec3::Zero();  ///< prior roll, pitch, yaw
  double tilt_sigma_deg = 0.5;       ///< prior attitude 1 sigma
  Vec3 lever_arm_m = Vec3::Zero();   ///< camera lever arm in body axes
  Vec3 mount_deg = Vec3::Zero();     ///< camera roll, pitch, yaw relative to straight down
  double exposure_s = 0.0;
  /// The matchers (vision::FixOptions::matcher).
  vision::Matcher matcher = vision::Matcher::kCombined;
  /// The reference image the correlator reads: this file; empty: the pixels
  /// the database holds, or for a database built without them, the image it
  /// was built from (its `source`, beside the database when a relative path)
  /// when it can be read, else the correlator says `no_reference` and the PnP
  /// alone runs (combined).
  std::string reference;
};

struct LocateReport {
  std::string frame;
  std::string reference;  ///< the reference image read for the correlator ("" none)
  geo::Lla prior;
  vision::FixResult result;  ///< the fix, or why it was declined (result.accepted())
};

/// Runs the frame through the fix pipeline. A declined fix is a report, not an
/// error; errors are unreadable inputs and a camera not of the frame's size.
Result<LocateReport> locateFrame(const LocateRequest& r);
std::string text(const LocateReport& r);

// ---- reference / frame (the simulator's imagery) ------------------------------------

struct ReferenceRequest {
  sim::Scenario scenario;
  std::string scenario_name = "the default scenario";  ///< in messages
  std::string out;                   ///< .png/.tif/.jpg (+ world file in degrees beside it) or .h5 (magvis HDF5)
  Vec2 centre_ne_m{8000.0, 5000.0};  ///< window centre from the scenario origin
  Vec2 size_ne_m{2000.0, 2000.0};    ///< window size north, east (both > 0)
};

struct ReferenceReport {
  std::string out, world_file;  ///< world_file empty for .h5
  int cols = 0, rows = 0;
  double gsd_m = 0.0;
  Vec2 centre_ne_m = Vec2::Zero();
  double centre_lat_deg = 0.0, centre_lon_deg = 0.0;
  bool dem = false;          ///< the window's DEM written with it (.h5; the scenario has relief)
  bool dem_dropped = false;  ///< the scenario has relief, and a world file cannot hold it
};

/// Writes a window of the scenario's procedural reference imagery with its
/// georeference (and its DEM in .h5 when the scenario has relief).
Result<ReferenceReport> exportReference(const ReferenceRequest& r);
std::string text(const ReferenceReport& r);

struct FrameRequest {
  sim::Scenario scenario;
  std::string scenario_name = "the default scenario";
  std::string out;                       ///< frame to write (.png); the calibration goes to OUT.yaml
  Vec3 at_neh_m{8000.0, 5000.0, 300.0};  ///< aircraft north, east from the origin; height above the ellipsoid
  Vec3 attitude_deg = Vec3::Zero();      ///< roll, pitch, yaw
  std::uint64_t index = 0;               ///< frame index (seeds its noise)
};

struct FrameReport {
  std::string out, calibration;
  int cols = 0, rows = 0;
  double agl_m = 0.0, land_fraction = 0.0, forest_fraction = 0.0, water_fraction = 0.0, cloud_fraction = 0.0;
  Vec3 lever_arm_m = Vec3::Zero();
  geo::Lla pose;
  Vec3 attitude_deg = Vec3::Zero();
};

/// Renders the scenario's camera frame from the pose and writes it with the camera's calibration.
Result<FrameReport> renderFrame(const FrameRequest& r);
std::string text(const FrameReport& r);

}  // namespace magvis::session
