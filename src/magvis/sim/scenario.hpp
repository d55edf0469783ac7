#pragma once
// A simulation scenario: every option of a simulated flight, with in-class
// defaults. Units are in the names; angles at this edge are in degrees.
// Parsing and validation live in io (io/scenario_file.hpp); this header is
// only the data. The YAML keys are the field names, nested as the structs are
// (e.g. `imu.gyro_arw_deg_per_rt_hr`, `trajectory.items[2].leg_m`).
#include <cstdint>
#include <string>
#include <vector>

#include "magvis/ins/imu_errors.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/mag/synthetic_map.hpp"

namespace magvis::sim {

/// A position given either absolutely (lat_deg/lon_deg) or as a north/east
/// offset from the scenario origin (trajectory.start); exactly one pair is set.
struct PlanPoint {
  bool absolute = false;
  double lat_deg = 0.0, lon_deg = 0.0;  ///< when absolute
  double north_m = 0.0, east_m = 0.0;   ///< offset from the origin otherwise
};

enum class PlanItemType { kWaypoint, kStraight, kRacetrack, kSurvey, kCalibrationBox };

/// One item of a flight plan. Which fields matter depends on `type`:
///  - waypoint:  `to` (fly to it, fly-by), alt_m, speed_m_s
///  - straight:  duration_s on the current heading, alt_m, speed_m_s
///  - racetrack: `to` = centre of the pattern, heading_deg of the long legs,
///               length_m (straight legs), width_m (turn diameter), laps, alt_m, speed_m_s
///  - survey:    `to` = south-west corner of the area, length_m (line length
///               along heading_deg), width_m (across), line_spacing_m, alt_m, speed_m_s
///               (lawnmower: lines alternate direction)
///  - calibration_box: `to` = start corner, heading_deg of the first leg,
///               length_m (leg length), alt_m, speed_m_s, and on each leg in turn
///               pitch_deg, roll_deg, yaw_deg manoeuvres of period_s × cycles
struct PlanItem {
  PlanItemType type = PlanItemType::kWaypoint;
  PlanPoint to;
  double alt_m = 300.0;            ///< altitude above the ellipsoid to fly at [m]
  double speed_m_s = 60.0;         ///< ground speed [m/s]
  double duration_s = 60.0;        ///< straight: how long [s]
  double heading_deg = 0.0;        ///< racetrack/survey/box orientation [deg from north]
  double length_m = 5000.0;        ///< racetrack legs, survey lines, box legs [m]
  double width_m = 2000.0;         ///< racetrack turn diameter, survey area width [m]
  double line_spacing_m = 1000.0;  ///< survey line spacing [m]
  int laps = 1;                    ///< racetrack laps
  double pitch_deg = 5.0;          ///< box: pitch manoeuvre amplitude [deg]
  double roll_deg = 10.0;          ///< box: roll manoeuvre amplitude [deg]
  double yaw_deg = 5.0;            ///< box: yaw manoeuvre amplitude [deg]
  double period_s = 6.0;           ///< box: manoeuvre period [s]
  int cycles = 3;                  ///< box: cycles of each manoeuvre per leg
};

struct TrajectoryOptions {
  double rate_Hz = 400.0;             ///< truth and IMU rate [Hz]
  double start_lat_deg = 39.05;       ///< origin and start position [deg]
  double start_lon_deg = -95.45;      ///< [deg]
  double start_alt_m = 300.0;         ///< [m, above the ellipsoid]
  double start_heading_deg = 0.0;     ///< [deg]
  double start_speed_m_s = 60.0;      ///< [m/s] (airborne start)
  double max_bank_deg = 25.0;         ///< guidance bank limit [deg]
  double roll_time_constant_s = 1.0;  ///< bank response to the command [s]
  double max_flight_path_deg = 5.0;   ///< climb/descent angle limit [deg]
  double max_accel_m_s2 = 1.0;        ///< speed change limit [m/s²]
  std::vector<PlanItem> items;        ///< flown in order
};

struct ImuOptions {
  std::string grade = "navigation";               ///< consumer | tactical | navigation | perfect
  ins::ImuErrorModel errors = ins::navigation();  ///< the grade's figures, each overridable
};

/// The navigation map made by a simulated aeromagnetic survey of the truth
/// (sim/survey_sim.hpp), levelled and gridded (mag/gridding.hpp), instead
/// of the truth's own grid. Needs a truth finer than the map
/// (map.truth_spacing_m > 0).
struct SurveyMapOptions {
  bool enabled = false;
  double line_spacing_m = 400.0;            ///< survey lines, north-south [m]
  double tie_spacing_m = 4000.0;            ///< tie lines, east-west [m]
  double alt_m = 300.0;                     ///< survey altitude (HAE) [m]
  double margin_m = 200.0;                  ///< lines start this far inside the map's area [m]
  double speed_m_s = 70.0;                  ///< [m/s]
  double rate_Hz = 10.0;                    ///< samples per second [Hz]
  double noise_nT = 0.1;                    ///< white noise 1σ [nT]
  double heading_error_nT = 1.5;            ///< ± on the two directions of flight [nT]
  double temporal_residual_nT = 1.0;        ///< temporal variation left after the base station, FOGM 1σ [nT]
  double temporal_residual_tau_s = 1800.0;  ///< its time constant [s]
  double line_offset_nT = 3.0;              ///< per-line level error 1σ [nT]
  double cell_m = 100.0;                    ///< map cell [m]
};

struct MapOptions {
  std::string file;                    ///< anomaly map (.h5 / CSV folder); empty: synthetic
  mag::SyntheticMapOptions synthetic;  ///< used when file is empty
  std::vector<double> levels_m;        ///< continuation levels [m]; empty: chosen from the flight's altitudes
  /// 0: the magnetometer's truth is the navigation map itself (the ideal
  /// world). > 0: a crustal field of map.synthetic's statistics on this finer
  /// grid, continued in 3-D (sim/crustal_truth.hpp), which the map does not
  /// hold exactly [m].
  double truth_spacing_m = 0.0;
  SurveyMapOptions survey;
};

struct ScalarMagOptions {
  double rate_Hz = 10.0;                ///< [Hz]
  double noise_nT = 0.05;               ///< white noise 1σ [nT]
  double temporal_fogm_sigma_nT = 3.0;  ///< temporal variation FOGM 1σ [nT]
  double temporal_fogm_tau_s = 600.0;   ///< its time constant [s]
  double diurnal_amplitude_nT = 10.0;   ///< diurnal variation amplitude [nT]
  double diurnal_period_s = 86400.0;    ///< [s]
  double diurnal_phase_deg = 0.0;       ///< phase at t = 0 [deg]
  /// Aircraft field as a vector model in body axes: permanent [nT], induced
  /// (3×3, row-major, nT per nT of body field) and eddy (3×3, row-major, nT per
  /// nT/s). The scalar sees its Tolles-Lawson projection (derived coefficients),
  /// the fluxgate the vector. Defaults give a cabin-like field of several hundred nT.
  std::vector<double> aircraft_permanent_nT{150.0, -80.0, 300.0};
  std::vector<double> aircraft_induced{8e-4, -2.5e-4, 1.5e-4, -2.5e-4, -6e-4, 2e-4, 1.5e-4, 2e-4, 5e-4};
  std::vector<double> aircraft_eddy_s{6e-4, -4e-4, 3e-4, -5e-4, 8e-4, -2e-4, 4e-4, -3e-4, 5e-4};
};

/// Aircraft field terms that Tolles-Lawson does not model (the world is not
/// the model): a permanent moment that drifts over the flight, a load that
/// switches on and off (a current-driven step), and an induced response
/// quadratic in the body field. Both magnetometers see them. Off by default.
struct AircraftExtraOptions {
  bool enabled = false;
  std::vector<double> permanent_drift_nT_per_h{1.5, -1.0, 2.0};  ///< body axes [nT/h]
  std::vector<double> load_step_nT{2.0, -1.5, 3.0};              ///< body field of the load when on [nT]
  double load_on_mean_s = 120.0;                                 ///< mean time on (exponential) [s]
  double load_off_mean_s = 300.0;                                ///< mean time off [s]
  /// Quadratic induced response: body field Q · (B ∘ B) / 50 000 nT, Q
  /// row-major [nT/nT] (B ∘ B the element-wise square of the body field).
  std::vector<double> induced_quadratic{2e-5, 0.0, -1e-5, 0.0, -2e-5, 1e-5, 1e-5, 0.0, 3e-5};
  std::uint64_t seed = 0;  ///< 0: the scenario's stream; else this seed for the load's switching
};

/// The magnetometers' and the barometer's clocks off the IMU ticks: each
/// sample is taken offset + jitter after the IMU tick it is due at (scalar
/// and vector magnetometer share one clock), its value the truth at that
/// time (interpolated between the two IMU ticks around it), its stamp that
/// time. offset + jitter is kept within [0, 0.9 × the sensor's period):
/// samples stay in order. Off by default (samples on the ticks).
struct ClockOptions {
  bool enabled = false;
  double mag_offset_s = 0.0123;  ///< [s]
  double mag_jitter_s = 0.0005;  ///< 1σ [s]
  double baro_offset_s = 0.037;  ///< [s]
  double baro_jitter_s = 0.002;  ///< 1σ [s]
  std::uint64_t seed = 0;        ///< 0: the scenario's stream
};

/// A magnetic base station: a ground magnetometer some tens of km from the
/// flight that records the temporal variation as it is at its site. Its
/// reading is the main field at its position, plus site_ratio × (the
/// temporal FOGM + the diurnal) the aircraft sees, plus a site difference of
/// its own (a FOGM: the variation is not the same tens of km away), plus
/// white noise. Written to the flight file as /base_station; `magvis run
/// --diurnal base_station` subtracts it as a survey does. Off by default.
struct BaseStationOptions {
  bool enabled = false;
  double north_m = 30000.0;    ///< position north of the flight's start [m]
  double east_m = 20000.0;     ///< east of it [m]
  double alt_m = 300.0;        ///< height above the ellipsoid [m]
  double rate_Hz = 1.0;        ///< samples per second [Hz] (at most the scalar magnetometer's rate)
  double noise_nT = 0.1;       ///< white noise 1σ [nT]
  double site_ratio = 0.95;    ///< the variation at the site over the one at the aircraft [-]
  double site_sigma_nT = 0.5;  ///< site difference FOGM 1σ [nT]
  double site_tau_s = 1800.0;  ///< its time constant [s]
  std::uint64_t seed = 0;      ///< 0: the scenario's stream
};

struct FluxgateOptions {
  double noise_nT = 1.0;                        ///< white noise per axis 1σ [nT]
  std::vector<double> bias_nT{5.0, -3.0, 2.0};  ///< constant bias per axis [nT]
  // Sampled with the scalar magnetometer (same rate and times).
};

struct BaroOptions {
  double rate_Hz = 10.0;       ///< [Hz]
  double noise_m = 0.5;        ///< white noise 1σ [m]
  double fogm_sigma_m = 5.0;   ///< bias FOGM 1σ [m]
  double fogm_tau_s = 1800.0;  ///< [s]
};

struct TerrainOptions {
  double cell_m = 50.0;           ///< raster cell [m]
  double forest_fraction = 0.15;  ///< share of the land that is forest [-]
  double lake_north_m = 6000.0;   ///< lake centre, offset from the origin [m]
  double lake_east_m = 14000.0;   ///< [m]
  double lake_radius_m = 2500.0;  ///< 0: no lake [m]
  double cloud_fraction = 0.05;   ///< share of the area under cloud [-]
  std::uint64_t seed = 7;
};

struct PositionFixOptions {
  bool enabled = true;
  double rate_Hz = 1.0;           ///< [Hz]
  double sigma_m = 3.0;           ///< horizontal 1σ per axis [m]
  double sigma_vertical_m = 5.0;  ///< [m]
  double latency_s = 0.3;         ///< processing time: available = t + latency [s]
  bool outage_over_water = true;
  bool outage_over_forest = true;
  bool outage_under_cloud = true;
};

/// A camera looking down (the vision aid): frames rendered from the truth over
/// procedural reference imagery (sim/camera_sim.hpp, sim/reference_imagery.hpp).
struct CameraOptions {
  bool enabled = false;
  double rate_Hz = 1.0;                                        ///< frames per second [Hz]
  int width = 640, height = 480;                               ///< [pixels]
  double hfov_deg = 60.0;                                      ///< horizontal field of view [deg]
  std::vector<double> distortion{-0.05, 0.01, 0.0, 0.0, 0.0};  ///< k1 k2 p1 p2 k3 (OpenCV)
  std::string calibration_file;  ///< OpenCV calibration YAML; overrides width, height, hfov_deg, distortion
  std::vector<double> lever_arm_m{1.0, 0.0, 0.5};  ///< body axes, from the body origin [m]
  double mount_roll_deg = 0.0;                     ///< camera rotation relative to straight down [deg]
  double mount_pitch_deg = 0.0;
  double mount_yaw_deg = 0.0;
  double noise_dn = 2.0;              ///< sensor noise 1σ [grey levels]
  double blur_px = 0.6;               ///< Gaussian blur 1σ [pixels]
  double gain_sigma = 0.08;           ///< exposure gain change 1σ, frame to frame [-]
  double latency_s = 0.3;             ///< processing budget: a fix is available this long after exposure [s]
  double reference_gsd_m = 1.0;       ///< reference imagery ground sample distance [m/pixel]
  int tile_px = 512;                  ///< reference and landmark tile size [pixels]
  double terrain_h_m = 0.0;           ///< flat terrain height above the ellipsoid [m]
  std::uint64_t reference_seed = 11;  ///< the procedural reference imagery
};

/// The world the camera sees against its reference imagery (docs/vision.md,
/// "Two epochs"): the reference is an orthophoto of one epoch, the camera
/// flies over another. Each term has its own switch and seed (seed 0: one
/// drawn from the scenario's seed); all off, the camera sees the reference
/// itself, over flat ground (scenarios/ideal.yaml).
struct SeasonOptions {
  bool enabled = false;
  std::uint64_t seed = 0;
  double parcel_change = 0.3;  ///< share of field parcels re-drawn: tone, crop or bare, row direction [-]
};
struct SunOptions {
  bool enabled = false;
  /// The sun of each epoch (azimuth from north, elevation); shadows fall
  /// away from it. Off: both at the reference's.
  double reference_azimuth_deg = 315.0, reference_elevation_deg = 60.0;
  double camera_azimuth_deg = 200.0, camera_elevation_deg = 35.0;
  double building_height_m = 6.0;  ///< town buildings: this, ± 40 % [m]
  double tree_height_m = 15.0;     ///< forest edges [m]
};
struct SensorOptions {
  bool enabled = false;
  double gamma = 0.6;     ///< the reference's response curve 255 (v/255)^gamma [-]
  bool invert = false;    ///< and inverted (a near-infrared band against a visible one)
  double blur_px = 0.8;   ///< the reference's optics, Gaussian 1σ [reference pixels]
  int jpeg_quality = 40;  ///< the reference's compression (JPEG quality, 1-100; 0: none)
  double
      camera_gsd_m = 0.5;  ///< the camera world's drawing resolution [m/pixel] (the reference: camera.reference_gsd_m)
};
struct ChangeOptions {
  bool enabled = false;
  std::uint64_t seed = 0;
  double fraction = 0.05;  ///< share of the area changed: new buildings, cleared or grown forest [-]
  double cell_m = 120.0;   ///< size of a changed patch [m]
};
struct ReliefOptions {
  bool enabled = false;
  std::uint64_t seed = 0;
  double amplitude_m = 100.0;  ///< hills: heights within ± this of camera.terrain_h_m [m]
  double scale_m = 3000.0;     ///< their horizontal scale [m]
  bool buildings = true;       ///< buildings stand up (relief displacement of roofs)
};
struct GeorefErrorOptions {
  bool enabled = false;
  std::uint64_t seed = 0;
  double sigma_m = 0.5;     ///< the reference mosaic's shift per block, 1σ per axis [m]
  double block_m = 2048.0;  ///< its blocks (one photo each) [m]
};
struct ImageryWorldOptions {
  SeasonOptions season;
  SunOptions sun;
  SensorOptions sensor;
  ChangeOptions change;
  ReliefOptions relief;
  GeorefErrorOptions georef;
};

struct Scenario {
  std::string name = "scenario";
  std::uint64_t seed = 1;            ///< master seed; each sensor has its own stream from it
  double year = 2026.5;              ///< decimal year for the main field
  double duration_s = 0.0;           ///< 0: the whole flight plan; else stop there [s]
  mag::MainFieldOptions main_field;  ///< WMM (or dipole for simulation)
  TrajectoryOptions trajectory;
  ImuOptions imu;
  MapOptions map;
  ScalarMagOptions scalar_mag;
  AircraftExtraOptions aircraft_extra;
  ClockOptions clocks;
  BaseStationOptions base_station;
  FluxgateOptions fluxgate;
  BaroOptions baro;
  TerrainOptions terrain;
  PositionFixOptions position_fix;
  CameraOptions camera;
  ImageryWorldOptions imagery;
  double truth_rate_Hz = 400.0;  ///< rate of the truth written to the flight file [Hz] (≤ the IMU rate)
};

/// Independent per-stream seed derived from the master seed (SplitMix64 of
/// seed ⊕ stream): the IMU, magnetometers, barometer and fixes never share a stream.
std::uint64_t streamSeed(std::uint64_t master, std::uint64_t stream);

}  // namespace magvis::sim
