# The embedded default scenario (magvis demo, magvis simulate), in a world
# that is not the filter's model:
#  - the magnetometer measures a 25 m crustal field continued in 3-D, and
#    the navigation map is what an aeromagnetic survey of it makes (lines
#    400 m apart, ties 4 km, with line offsets, heading error, a temporal
#    residual and noise), levelled and gridded to 100 m with its per-cell
#    1 sigma (`magvis map grid`);
#  - a base station 36 km away records the temporal variation
#    (`magvis run --diurnal base_station`);
#  - the camera flies over another epoch of its reference orthophoto: another
#    season, sun and sensor, 5 % of the land changed, hills of ±100 m with
#    buildings standing on them, and a reference mosaic off by 0.5 m per
#    block (`imagery`; docs/vision.md).
# scenarios/ideal.yaml is the same flight in the filter's own world. Terms
# of the world that stay off here: `clocks` (samples off the IMU ticks) and
# `aircraft_extra` (aircraft field outside Tolles-Lawson); docs/mag.md.
# The flight: about an hour
# over a 30 x 30 km synthetic anomaly map with quiet and active regions.
#  1. take-off position known (GNSS at start), climb to 3 km;
#  2. a Tolles-Lawson calibration box at 3 km (pitch, roll, yaw manoeuvres on
#     each leg) — the coefficients are fitted from it;
#  3. GNSS lost: descend to 300 m and fly north-south survey lines over
#     fields, forest, towns and a lake (no vision fixes over water, forest or
#     under cloud).
# Positions are north/east offsets [m] from the start; the map's south-west
# corner is 2.2 km south and 2.6 km west of it.
name: default
seed: 1
year: 2026.5
main_field:
  name: wmm2025
  allow_dipole: true          # simulation: the built-in dipole if WMM files are absent
trajectory:
  rate_Hz: 400
  start_lat_deg: 39.02
  start_lon_deg: -95.47
  start_alt_m: 300
  start_heading_deg: 45
  start_speed_m_s: 60
  max_bank_deg: 25
  max_flight_path_deg: 8
  items:
    - {type: waypoint, north_m: 16000, east_m: 12000, alt_m: 3000, speed_m_s: 70}
    - {type: calibration_box, north_m: 16000, east_m: 12000, heading_deg: 0, length_m: 6000,
       alt_m: 3000, speed_m_s: 70, pitch_deg: 5, roll_deg: 10, yaw_deg: 5, period_s: 6, cycles: 3}
    - {type: waypoint, north_m: 4000, east_m: 9000, alt_m: 300, speed_m_s: 60}
    - {type: survey, north_m: 4000, east_m: 2000, heading_deg: 0, length_m: 18000, width_m: 7000,
       line_spacing_m: 1000, alt_m: 300, speed_m_s: 60}
imu:
  grade: navigation
map:
  synthetic:
    lat0_deg: 39.0
    lon0_deg: -95.5
    extent_north_m: 30000
    extent_east_m: 30000
    spacing_m: 100
    alt_m: 300
    rms_nT: 100
    seed: 1
  truth_spacing_m: 25
  survey:
    enabled: true
    line_spacing_m: 400
    tie_spacing_m: 4000
    alt_m: 300
    noise_nT: 0.1
    heading_error_nT: 1.5
    temporal_residual_nT: 1.0
    line_offset_nT: 3.0
    cell_m: 100
scalar_mag:
  rate_Hz: 10
  noise_nT: 0.05
  temporal_fogm_sigma_nT: 3
  temporal_fogm_tau_s: 600
  diurnal_amplitude_nT: 10
baro:
  rate_Hz: 10
terrain:
  lake_north_m: 13000
  lake_east_m: 6000
  lake_radius_m: 1800
  forest_fraction: 0.15
  cloud_fraction: 0.05
position_fix:
  rate_Hz: 1
  sigma_m: 3
  latency_s: 0.3
camera:                       # downward camera over procedural reference imagery (frames rendered from the truth)
  enabled: true
  rate_Hz: 1
  width: 640
  height: 480
  hfov_deg: 60
  distortion: [-0.05, 0.01, 0, 0, 0]
  lever_arm_m: [1.0, 0.0, 0.5]
  reference_gsd_m: 1.0
  terrain_h_m: -100           # the ground's mean height (the relief's hills within ±100 m of it) [m]
imagery:                      # the camera's world is not its reference orthophoto (docs/vision.md, "Two epochs")
  season: {enabled: true, parcel_change: 0.3}   # 30 % of the parcels re-planted, bare or re-divided
  sun: {enabled: true, reference_azimuth_deg: 315, reference_elevation_deg: 60,
        camera_azimuth_deg: 200, camera_elevation_deg: 35}   # shadows 115 deg apart
  sensor: {enabled: true, gamma: 0.6, blur_px: 0.8, jpeg_quality: 40, camera_gsd_m: 0.5}  # the reference at 1 m
  change: {enabled: true, fraction: 0.05}       # new buildings, forest cleared or grown
  relief: {enabled: true, amplitude_m: 100, scale_m: 3000, buildings: true}
  georef: {enabled: true, sigma_m: 0.5, block_m: 2048}   # the reference mosaic's georeferencing error
truth_rate_Hz: 400            # the truth at the IMU rate (about 440 MB per hour of flight; 10 for small files)
base_station:
  enabled: true
