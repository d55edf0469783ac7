# The ideal world (model conformance): the magnetometer measures the
# navigation map itself, on the IMU ticks, with an aircraft field that is
# exactly a Tolles-Lawson field and no base station, and the camera sees
# its reference imagery itself over flat ground (no `imagery` section). The
# filter's models are the world's here; scenarios/default.yaml is the honest world.
# Otherwise the embedded default scenario: about an hour
# over a 30 x 30 km synthetic anomaly map with quiet and active regions.
#  1. take-off position known (GNSS at start), climb to 3 km;
#  2. a Tolles-Lawson calibration box at 3 km (pitch, roll, yaw manoeuvres on
#     each leg) — the coefficients are fitted from it;
#  3. GNSS lost: descend to 300 m and fly north-south survey lines over
#     fields, forest, towns and a lake (no vision fixes over water, forest or
#     under cloud).
# Positions are north/east offsets [m] from the start; the map's south-west
# corner is 2.2 km south and 2.6 km west of it.
name: ideal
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
truth_rate_Hz: 400            # the truth at the IMU rate (about 440 MB per hour of flight; 10 for small files)
