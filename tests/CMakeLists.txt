if(MAGVIS_PCH)
  magvis_pch_target(magvis_pch_test DEPS Eigen3::Eigen GTest::gtest
    HEADERS ${MAGVIS_PCH_STD} <Eigen/Core> <Eigen/Geometry> <gtest/gtest.h>)
endif()

add_library(magvis_test_support INTERFACE)
target_include_directories(magvis_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

magvis_test(core_time_test SOURCES core/time_test.cpp DEPS magvis::core)
magvis_test(core_result_test SOURCES core/result_test.cpp DEPS magvis::core)
magvis_test(core_partial_file_test SOURCES core/partial_file_test.cpp DEPS magvis::core)
magvis_test(sample_sample_test SOURCES sample/sample_test.cpp DEPS magvis::sample)
magvis_test(core_ring_buffer_test SOURCES core/ring_buffer_test.cpp DEPS magvis::core)
magvis_test(geo_wgs84_test SOURCES geo/wgs84_test.cpp DEPS magvis::geo)
magvis_test(geo_attitude_test SOURCES geo/attitude_test.cpp
  DEPS magvis::geo magvis::io magvis_test_support)
magvis_test(mag_main_field_test SOURCES mag/main_field_test.cpp
  DEPS magvis::mag magvis_test_support)
magvis_test(mag_map_test SOURCES mag/map_test.cpp
  DEPS magvis::mag magvis::io magvis_test_support)
magvis_test(mag_continuation_test SOURCES mag/continuation_test.cpp
  DEPS magvis::mag magvis::io magvis_test_support)
magvis_test(mag_map_stack_test SOURCES mag/map_stack_test.cpp DEPS magvis::mag)
magvis_test(mag_map_error_test SOURCES mag/map_error_test.cpp DEPS magvis::mag)
magvis_test(mag_synthetic_map_test SOURCES mag/synthetic_map_test.cpp DEPS magvis::mag)
magvis_test(mag_gridding_test SOURCES mag/gridding_test.cpp DEPS magvis::mag magvis_test_support)
magvis_test(mag_butterworth_test SOURCES mag/butterworth_test.cpp DEPS magvis::mag)
magvis_test(mag_tolles_lawson_test SOURCES mag/tolles_lawson_test.cpp
  DEPS magvis::mag magvis::io magvis::sim magvis_test_support)
target_link_options(mag_tolles_lawson_test PRIVATE -Wl,--wrap=malloc)
magvis_test(io_h5_test SOURCES io/h5_test.cpp DEPS magvis::io magvis_test_support)
magvis_test(io_netcdf3_check_test SOURCES io/netcdf3_check_test.cpp DEPS magvis::io magvis_test_support)
magvis_test(io_map_file_test SOURCES io/map_file_test.cpp DEPS magvis::io magvis_test_support)
magvis_test(io_map_gdal_test SOURCES io/map_gdal_test.cpp DEPS magvis::io PkgConfig::MATIO magvis_test_support)
magvis_test(io_flat_flight_test SOURCES io/flat_flight_test.cpp DEPS magvis::io)
magvis_test(io_flat_ins_test SOURCES io/flat_ins_test.cpp DEPS magvis::io magvis::geo)
magvis_test(io_flat_table_test SOURCES io/flat_table_test.cpp DEPS magvis::io)
magvis_test(io_survey_file_test SOURCES io/survey_file_test.cpp DEPS magvis::io magvis::session magvis_test_support)
magvis_test(io_xyz_convert_test SOURCES io/xyz_convert_test.cpp DEPS magvis::io)
magvis_test(io_flight_reader_test SOURCES io/flight_reader_test.cpp DEPS magvis::io magvis::session magvis::config)
magvis_test(vision_vision_files_test SOURCES vision/vision_files_test.cpp DEPS magvis::vision)
magvis_test(io_solution_writer_test SOURCES io/solution_writer_test.cpp DEPS magvis::io)
# config: the schema engine and every YAML reader (scenarios, run configuration, Tolles-Lawson files).
magvis_test(config_schema_test SOURCES config/schema_test.cpp DEPS magvis::config)
magvis_test(config_run_config_test SOURCES config/run_config_test.cpp DEPS magvis::config)
magvis_test(config_filter_config_test SOURCES config/filter_config_test.cpp DEPS magvis::config)
magvis_test(config_main_field_config_test SOURCES config/main_field_config_test.cpp DEPS magvis::config)
magvis_test(config_scenario_file_test SOURCES config/scenario_file_test.cpp DEPS magvis::config)
magvis_test(config_fault_plan_test SOURCES config/fault_plan_test.cpp DEPS magvis::config)
magvis_test(config_tl_coefficients_test SOURCES config/tl_coefficients_test.cpp DEPS magvis::config)
magvis_test(ins_strapdown_test SOURCES ins/strapdown_test.cpp
  DEPS magvis::ins magvis::sim LABELS integration)
magvis_test(ins_pinson_test SOURCES ins/pinson_test.cpp DEPS magvis::ins magvis::sim)
magvis_test(ins_pinson_mc_test SOURCES ins/pinson_mc_test.cpp
  DEPS magvis::ins magvis::sim LABELS integration)
magvis_test(ins_magnav_compat_test SOURCES ins/magnav_compat_test.cpp
  DEPS magvis::ins magvis::io magvis_test_support)
magvis_test(ins_nav_error_test SOURCES ins/nav_error_test.cpp DEPS magvis::ins)
magvis_test(ins_imu_errors_test SOURCES ins/imu_errors_test.cpp DEPS magvis::ins)
magvis_test(filter_magnav_ekf_test SOURCES filter/magnav_ekf_test.cpp
  DEPS magvis::filter magvis::io magvis_test_support)
target_link_options(filter_magnav_ekf_test PRIVATE -Wl,--wrap=malloc)
magvis_test(filter_eskf_test SOURCES filter/eskf_test.cpp DEPS magvis::filter)
magvis_test(filter_mpf_test SOURCES filter/mpf_test.cpp DEPS magvis::filter)
magvis_test(filter_measurements_test SOURCES filter/measurements_test.cpp DEPS magvis::filter magvis::mag
  magvis_test_support)
magvis_test(eval_metrics_test SOURCES eval/metrics_test.cpp DEPS magvis::eval)
magvis_test(engine_navigator_test SOURCES engine/navigator_test.cpp DEPS magvis::engine magvis::sim magvis::io magvis::config
  magvis_test_support LABELS integration)
target_compile_definitions(engine_navigator_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_options(engine_navigator_test PRIVATE -Wl,--wrap=malloc)
magvis_test(engine_engine_test SOURCES engine/engine_test.cpp DEPS magvis::engine magvis::sim magvis::io magvis::config
  magvis_test_support
  LABELS integration)
target_compile_definitions(engine_engine_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
magvis_test(engine_aid_timing_test SOURCES engine/aid_timing_test.cpp DEPS magvis::engine magvis::sim)
magvis_test(engine_delayed_fusion_test SOURCES engine/delayed_fusion_test.cpp
  DEPS magvis::engine magvis::sim magvis::io magvis::config magvis_test_support LABELS integration)
target_compile_definitions(engine_delayed_fusion_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_options(engine_delayed_fusion_test PRIVATE -Wl,--wrap=malloc)
magvis_test(engine_reacquire_test SOURCES engine/reacquire_test.cpp
  DEPS magvis::engine magvis::sim magvis::config magvis_test_support LABELS integration)
target_compile_definitions(engine_reacquire_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
magvis_test(engine_crlb_test SOURCES engine/crlb_test.cpp DEPS magvis::engine magvis::mag)
magvis_test(engine_calibration_test SOURCES engine/calibration_test.cpp DEPS magvis::engine magvis::sim)
magvis_test(sim_kinematic_trajectory_test SOURCES sim/kinematic_trajectory_test.cpp DEPS magvis::sim)
magvis_test(sim_imu_error_sim_test SOURCES sim/imu_error_sim_test.cpp DEPS magvis::sim)
magvis_test(sim_imu_statistics_test SOURCES sim/imu_statistics_test.cpp DEPS magvis::sim magvis_test_support LABELS integration)
magvis_test(sim_calibration_flight_test SOURCES sim/calibration_flight_test.cpp DEPS magvis::sim)
magvis_test(sim_flight_plan_test SOURCES sim/flight_plan_test.cpp DEPS magvis::sim LABELS integration)
magvis_test(sim_terrain_test SOURCES sim/terrain_test.cpp DEPS magvis::sim)
magvis_test(sim_crustal_truth_test SOURCES sim/crustal_truth_test.cpp DEPS magvis::sim)
magvis_test(sim_survey_sim_test SOURCES sim/survey_sim_test.cpp DEPS magvis::sim)
magvis_test(sim_magnetic_world_test SOURCES sim/magnetic_world_test.cpp DEPS magvis::sim)
magvis_test(sim_reference_imagery_test SOURCES sim/reference_imagery_test.cpp DEPS magvis::sim)
magvis_test(sim_camera_sim_test SOURCES sim/camera_sim_test.cpp DEPS magvis::sim)
magvis_test(sim_imagery_epoch_test SOURCES sim/imagery_epoch_test.cpp DEPS magvis::sim magvis::vision)
magvis_test(sim_vision_pipeline_test SOURCES sim/vision_pipeline_test.cpp DEPS magvis::sim magvis::vision
  PREFIX vision. LABELS integration)
magvis_test(sim_flight_simulator_test SOURCES sim/flight_simulator_test.cpp DEPS magvis::sim magvis::io magvis::config
  LABELS integration)
target_compile_definitions(sim_flight_simulator_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
magvis_test(sim_sensor_statistics_test SOURCES sim/sensor_statistics_test.cpp DEPS magvis::sim magvis::io magvis::config
  magvis_test_support
  LABELS integration)
target_compile_definitions(sim_sensor_statistics_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The command-line tests (the magvis executable), unless the apps are not
# built (MAGVIS_BUILD_APPS=OFF: the sanitizer pass of .ci/run).
if(MAGVIS_BUILD_APPS)
# The command line: the demo with a perfect IMU must end both runs within
# 0.5 m of the truth, horizontally and vertically; bad options are refused.
add_test(NAME app_ins_demo_perfect COMMAND magvis ins-demo)
set_tests_properties(app_ins_demo_perfect PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "final: horizontal 0\\.[0-4][0-9]* m, down -?0\\.[0-4][0-9]* m[^\n]*\n.*final: horizontal 0\\.[0-4][0-9]* m, down -?0\\.[0-4][0-9]* m")
add_test(NAME app_ins_demo_rejects_bad_grade COMMAND magvis ins-demo --imu superb)
set_tests_properties(app_ins_demo_rejects_bad_grade PROPERTIES LABELS unit WILL_FAIL TRUE)

# `magvis map`: synthesize, describe, continue (HDF5 and CSV), refuse bad input.
set(MAP_CLI_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli_maps)
file(MAKE_DIRECTORY ${MAP_CLI_DIR})
add_test(NAME app_map_synth_info
  COMMAND sh -c "$<TARGET_FILE:magvis> map synth --extent 6,4 --seed 3 -o ${MAP_CLI_DIR}/s.h5 && $<TARGET_FILE:magvis> map info ${MAP_CLI_DIR}/s.h5")
set_tests_properties(app_map_synth_info PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "61 rows \\(lat\\) x 41 columns.*step [0-9.e-]+ deg \\(100.00 m\\).*extent +6.00 km north x 4.00 km east.*rms 100.000 nT.*masked +0.00 %")
add_test(NAME app_map_upward_levels_csv
  COMMAND sh -c "$<TARGET_FILE:magvis> map synth --extent 4,4 -o ${MAP_CLI_DIR}/b.h5 && $<TARGET_FILE:magvis> map upward ${MAP_CLI_DIR}/b.h5 ${MAP_CLI_DIR}/up --levels 500,800 && $<TARGET_FILE:magvis> map info ${MAP_CLI_DIR}/up_800m")
set_tests_properties(app_map_upward_levels_csv PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "wrote [^\n]*up_500m \\(altitude 500.00 m\\).*altitude +800.00 m")
# `magvis map convert` and `map info` through GDAL: a MAMMAL GeoTIFF shows its
# CRS, bands and no-data; netCDF keeps only F and says so; reading it back
# needs --alt, and info then shows the same grid.
add_test(NAME app_map_convert_geotiff_info
  COMMAND sh -c "$<TARGET_FILE:magvis> map synth --extent 3,2 --seed 5 -o ${MAP_CLI_DIR}/g.h5 >/dev/null && $<TARGET_FILE:magvis> map convert ${MAP_CLI_DIR}/g.h5 ${MAP_CLI_DIR}/g.tif --gradients && $<TARGET_FILE:magvis> map info ${MAP_CLI_DIR}/g.tif")
set_tests_properties(app_map_convert_geotiff_info PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "wrote [^\n]*g.tif: GeoTIFF \\(MAMMAL\\).*31 rows \\(lat\\) x 21 columns.*1 sigma +none in the file.*format +GDAL GTiff, 21 x 31 pixels.*crs +WGS 84 \\(EPSG:4326\\).*band +1 F: Float64, no-data nan.*band +2 dX.*band +3 dY.*band +4 ALT")
add_test(NAME app_map_convert_netcdf_needs_alt
  COMMAND sh -c "$<TARGET_FILE:magvis> map synth --extent 3,2 --seed 5 -o ${MAP_CLI_DIR}/n.h5 >/dev/null && $<TARGET_FILE:magvis> map convert ${MAP_CLI_DIR}/n.h5 ${MAP_CLI_DIR}/n.nc && ! $<TARGET_FILE:magvis> map info ${MAP_CLI_DIR}/n.nc 2>&1 && $<TARGET_FILE:magvis> map info ${MAP_CLI_DIR}/n.nc --alt 300")
set_tests_properties(app_map_convert_netcdf_needs_alt PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "not kept in netCDF: the altitude \\(300.000 m\\).*n.nc: no ALT band; give the altitude.*31 rows \\(lat\\) x 21 columns.*altitude +300.00 m.*format +GDAL netCDF")
add_test(NAME app_map_downward_needs_alpha
  COMMAND sh -c "$<TARGET_FILE:magvis> map synth --extent 2,2 -o ${MAP_CLI_DIR}/d.h5 >/dev/null && $<TARGET_FILE:magvis> map upward ${MAP_CLI_DIR}/d.h5 ${MAP_CLI_DIR}/dd.h5 --dz -50 2>&1; test $? -eq 2")
set_tests_properties(app_map_downward_needs_alpha PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "needs a Tikhonov regularization alpha > 0")

# `map upward --dz 1e6`: refused with dz and the bound (the padding overflowed an int).
add_test(NAME app_map_upward_refuses_a_dz_of_1e6_m
  COMMAND sh -c "$<TARGET_FILE:magvis> map synth --extent 2,2 -o ${MAP_CLI_DIR}/z.h5 >/dev/null && $<TARGET_FILE:magvis> map upward ${MAP_CLI_DIR}/z.h5 ${MAP_CLI_DIR}/zz.h5 --dz 1e6 2>&1; echo exit $?")
set_tests_properties(app_map_upward_refuses_a_dz_of_1e6_m PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "z.h5: continuation: dz = 1e\\+06 m is beyond the ±100000 m continuation takes\nexit 2")

# `magvis field` against the first official WMM2025 test point: the bundled
# model found by itself (data/magnetic, beside the source tree the binary was
# built from), the same folder given by hand, and found beside an installed
# binary (share/magvis/magnetic) with the source tree out of reach.
set(MAGVIS_WMM_POINT "north east down  6521\\.6 145\\.9 54791\\.5 nT.*F 55178\\.5 nT, H 6523\\.2 nT, D 1\\.28 deg, I 83\\.21 deg")
add_test(NAME app_field_wmm_test_point
  COMMAND sh -c "env -u GEOGRAPHICLIB_MAGNETIC_PATH $<TARGET_FILE:magvis> field --lat 80 --lon 0 --alt 0 --date 2025")
set_tests_properties(app_field_wmm_test_point PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "model +wmm2025 from ${PROJECT_SOURCE_DIR}/data/magnetic.*${MAGVIS_WMM_POINT}")
add_test(NAME app_field_wmm_model_dir
  COMMAND sh -c "$<TARGET_FILE:magvis> field --lat 80 --lon 0 --alt 0 --date 2025 --model-dir ${PROJECT_SOURCE_DIR}/data/magnetic")
set_tests_properties(app_field_wmm_model_dir PROPERTIES LABELS integration PASS_REGULAR_EXPRESSION "${MAGVIS_WMM_POINT}")
set(INSTALL_DIR ${CMAKE_CURRENT_BINARY_DIR}/install_test)
add_test(NAME app_field_wmm_installed
  COMMAND sh -c "rm -rf ${INSTALL_DIR} && ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${INSTALL_DIR} >/dev/null && env -u GEOGRAPHICLIB_MAGNETIC_PATH ${INSTALL_DIR}/bin/magvis field --lat 80 --lon 0 --alt 0 --date 2025")
set_tests_properties(app_field_wmm_installed PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "model +wmm2025 from ${INSTALL_DIR}/share/magvis/magnetic.*${MAGVIS_WMM_POINT}")
add_test(NAME app_field_refuses_missing_model
  COMMAND sh -c "$<TARGET_FILE:magvis> field --lat 10 --lon 10 --model-dir /nonexistent 2>&1")
set_tests_properties(app_field_refuses_missing_model PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "cannot be loaded from folder '/nonexistent'.*geographiclib-get-magnetic wmm2025")

magvis_test(mag_continuation_gmt_test SOURCES mag/continuation_gmt_test.cpp
  DEPS magvis::mag magvis_test_support LABELS slow)
add_test(NAME app_field_model_dir_from_config
  COMMAND sh -c "printf 'magnetic_model:\\n  dir: %s\\n' ${PROJECT_SOURCE_DIR}/data/magnetic > ${MAP_CLI_DIR}/field.yaml; $<TARGET_FILE:magvis> field --config ${MAP_CLI_DIR}/field.yaml --lat 0 --lon 120 --date 2025")
set_tests_properties(app_field_model_dir_from_config PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "north east down  39677\\.8 -109\\.6 -10580\\.2 nT")

# `magvis calibrate` / `magvis compensate` on a seeded calibration + validation flight.
add_executable(tl_flight_fixture tools/tl_flight_fixture.cpp)
target_link_libraries(tl_flight_fixture PRIVATE magvis::io magvis::sim magvis_test_support magvis_warnings)
set(TL_CLI_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli_tl)
file(MAKE_DIRECTORY ${TL_CLI_DIR})
add_test(NAME app_tl_fixture COMMAND tl_flight_fixture write ${TL_CLI_DIR}/flight.h5)
set_tests_properties(app_tl_fixture PROPERTIES LABELS integration FIXTURES_SETUP tl_flight)
add_test(NAME app_calibrate_box
  COMMAND magvis calibrate ${TL_CLI_DIR}/flight.h5 --segment 0:476 -o ${TL_CLI_DIR}/coeffs.yaml)
set_tests_properties(app_calibrate_box PROPERTIES LABELS integration FIXTURES_REQUIRED tl_flight
  FIXTURES_SETUP tl_coeffs
  PASS_REGULAR_EXPRESSION "4761 samples at 10 Hz \\(4721 fitted.*improvement    [1-9][0-9][0-9]+\\.[0-9]+\n")
add_test(NAME app_compensate_validation
  COMMAND sh -c "$<TARGET_FILE:magvis> compensate ${TL_CLI_DIR}/flight.h5 ${TL_CLI_DIR}/coeffs.yaml -o ${TL_CLI_DIR}/out.h5 && $<TARGET_FILE:tl_flight_fixture> check ${TL_CLI_DIR}/flight.h5 ${TL_CLI_DIR}/out.h5 1.0")
set_tests_properties(app_compensate_validation PROPERTIES LABELS integration FIXTURES_REQUIRED "tl_flight;tl_coeffs"
  PASS_REGULAR_EXPRESSION "rejected       1 non-finite.*restarts       1 .*validation: [0-9]+ samples, 1 NaN, .*: within tolerance")
# -o pointing at the input (on a copy of the fixture): refused, the input intact.
add_test(NAME app_compensate_refuses_to_overwrite_its_input
  COMMAND sh -c "cp ${TL_CLI_DIR}/flight.h5 ${TL_CLI_DIR}/self.h5 && $<TARGET_FILE:magvis> compensate ${TL_CLI_DIR}/self.h5 ${TL_CLI_DIR}/coeffs.yaml -o ${TL_CLI_DIR}/./self.h5 2>&1; rc=$?; cmp ${TL_CLI_DIR}/flight.h5 ${TL_CLI_DIR}/self.h5 && echo input-intact; echo exit $rc")
set_tests_properties(app_compensate_refuses_to_overwrite_its_input PROPERTIES LABELS integration
  FIXTURES_REQUIRED "tl_flight;tl_coeffs"
  PASS_REGULAR_EXPRESSION "-o [^ ]*/\\./self.h5 is the flight [^ ]*/self.h5: refusing to write over an input
input-intact
exit 2")
add_test(NAME app_calibrate_refuses_short_segment
  COMMAND sh -c "$<TARGET_FILE:magvis> calibrate ${TL_CLI_DIR}/flight.h5 --segment 0:15 -o ${TL_CLI_DIR}/short.yaml 2>&1; test $? -eq 2")
set_tests_properties(app_calibrate_refuses_short_segment PROPERTIES LABELS integration FIXTURES_REQUIRED tl_flight
  PASS_REGULAR_EXPRESSION "segment 0:15\\): Tolles-Lawson fit: the segment has 151 samples; 18 terms with trim 20 need at least 220")
add_test(NAME app_calibrate_refuses_missing_dataset
  COMMAND sh -c "$<TARGET_FILE:magvis> calibrate ${TL_CLI_DIR}/flight.h5 --segment 0:300 --scalar mag_3_uc -o ${TL_CLI_DIR}/x.yaml 2>&1; test $? -eq 2")
set_tests_properties(app_calibrate_refuses_missing_dataset PROPERTIES LABELS integration FIXTURES_REQUIRED tl_flight
  PASS_REGULAR_EXPRESSION "flight.h5: no dataset 'mag_3_uc'")

# Hostile input to `magvis run`: short flights of the default scenario with one
# stream tampered (tools/hostile_flight_fixture.cpp), and flat files edited
# with sed/awk; each must end in a clear error naming the file, the field, the
# row and the values, or be counted and reported while the run goes on.
add_executable(hostile_flight_fixture tools/hostile_flight_fixture.cpp)
target_link_libraries(hostile_flight_fixture PRIVATE magvis::session magvis::config magvis_warnings)
set(HOSTILE_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli_hostile)
file(MAKE_DIRECTORY ${HOSTILE_DIR})
set(HOSTILE_FIXTURE "$<TARGET_FILE:hostile_flight_fixture> ${PROJECT_SOURCE_DIR}/scenarios/default.yaml")

# magvis-flight files (20 s, 8000 IMU rows at 400 Hz): a duplicated IMU row is
# usable data, counted as a rejected duplicate while the run goes on (every
# row duplicated: each copy counted); IMU rows in reverse order, an IMU row
# whose interval overlaps the one before (10 ns after it), a run that fused
# no IMU sample, and an initial state (the first truth row) that is not one
# are refused naming the file, the dataset, the row and the values.
function(hostile_run name mode)
  add_test(NAME ${name}
    COMMAND sh -c "F=${HOSTILE_DIR}/${mode}.h5; ${HOSTILE_FIXTURE} ${mode} $F >/dev/null || exit 1; $<TARGET_FILE:magvis> run $F -o ${HOSTILE_DIR}/${mode}_out 2>&1; rc=$?; rm -f $F; echo exit $rc")
  set_tests_properties(${name} PROPERTIES LABELS integration PASS_REGULAR_EXPRESSION "${ARGN}")
endfunction()
hostile_run(app_run_counts_a_duplicated_first_imu_row dup_first_imu
  "imu +fused 8000, duplicate 1\n.*exit 0")
hostile_run(app_run_counts_every_imu_row_duplicated dup_all_imu
  "imu +fused 8000, duplicate 8000\n.*exit 0")
hostile_run(app_run_refuses_imu_rows_in_reverse_order reversed_imu
  "reversed_imu.h5: dataset '/imu': t_s runs backwards, from 20 s in row 0 to 0.0025 s in row 7999[^\n]*\n.*exit 2")
hostile_run(app_run_refuses_an_imu_row_overlapping_the_one_before ns_first_step
  "ns_first_step.h5: dataset '/imu' row 1: t_s = 0.00250001 s is 1e-08 s after row 0 \\(t_s = 0.0025 s\\) but dt_s = 0.0025 s[^\n]*overlap.*exit 2")
hostile_run(app_run_refuses_a_run_that_fused_no_imu_sample nan_imu
  "nan_imu.h5: no IMU sample was fused \\(8000 rejected: non_finite 8000\\)[^\n]*not a result.*exit 2")
hostile_run(app_run_refuses_a_nan_initial_state nan_first_truth
  "nan_first_truth.h5: dataset '/truth' row 0 \\(the initial state\\): lat_rad = nan.*exit 2")
hostile_run(app_run_refuses_an_initial_latitude_of_114_deg lat114_truth
  "lat114_truth.h5: dataset '/truth' row 0 \\(the initial state\\): lat_rad = 1.9896[0-9]* \\(114 deg\\) is not a latitude.*exit 2")
hostile_run(app_run_refuses_a_zero_initial_quaternion zero_quat_truth
  "zero_quat_truth.h5: dataset '/truth' row 0 \\(the initial state\\): the attitude quaternion \\(qw qx qy qz\\) = \\(0 0 0 0\\) has norm 0[^\n]*unit.*exit 2")

# A map with a hole (the flight's own /map masked and NaN within 500 m of the
# start): run and serve navigate on it, the magnetometer counted off the map
# over the hole, every solution finite (a masked map was refused before).
add_test(NAME app_run_and_serve_navigate_a_map_with_a_hole
  COMMAND sh -c "D=${HOSTILE_DIR}/hole; rm -rf $D; mkdir -p $D; ${HOSTILE_FIXTURE} map_hole $D/f.h5 || exit 1; $<TARGET_FILE:magvis> run $D/f.h5 -o $D/out 2>&1; echo run exit $?; echo non-finite states: `cut -d, -f1-21 $D/out/solution.csv | grep -ci nan`; $<TARGET_FILE:magvis> replay $D/f.h5 --record $D/f.lcm --speed 0 >/dev/null && $<TARGET_FILE:magvis> serve --in file://$D/f.lcm --flight $D/f.h5 2>&1; echo serve exit $?")
set_tests_properties(app_run_and_serve_navigate_a_map_with_a_hole PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "map hole: [1-9][0-9]* cells.*imu +fused 8000\nscalar_mag +fused [0-9]+, chi2_gate [0-9]+, off_map [1-9][0-9]*\n.*run exit 0\nnon-finite states: 0\n.*imu +fused 8000\nscalar_mag +fused [0-9]+, chi2_gate [0-9]+, off_map [1-9][0-9]*\n.*serve exit 0")

# A western flight (-95.45 deg) on its map given in 0..360 deg longitudes: the
# queries are taken into the map's convention, so the run's magnetometer
# innovations are those of the same flight on its -180..180 map, to the
# printed digit (each sample was off the map before). Without bias steps
# (mag_step_count 0) every reading is gated (no compensation): the state
# stays that of the INS and the innovations compare to the bit.
add_test(NAME app_run_navigates_a_western_flight_on_a_0_360_map
  COMMAND sh -c "D=${HOSTILE_DIR}/lon360; rm -rf $D; mkdir -p $D; ${HOSTILE_FIXTURE} clean $D/a.h5 >/dev/null && ${HOSTILE_FIXTURE} map_0_360 $D/b.h5 || exit 1; printf 'filter:\\n  mag_step_count: 0\\n' > $D/c.yaml; $<TARGET_FILE:magvis> run $D/a.h5 --config $D/c.yaml -o $D/a >/dev/null 2>&1 && $<TARGET_FILE:magvis> run $D/b.h5 --config $D/c.yaml -o $D/b 2>&1; echo exit $?; cmp $D/a/innovations.csv $D/b/innovations.csv && echo same innovations; wc -l < $D/b/innovations.csv")
set_tests_properties(app_run_navigates_a_western_flight_on_a_0_360_map PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "map longitudes 264\\.[0-9]+ \\.\\. 264\\.[0-9]+ deg.*scalar_mag +fused 0, chi2_gate 201\n.*exit 0\nsame innovations\n202\n")

# MagNav.jl flat flights (CSV, 201 rows at 10 Hz) edited with sed and awk.
set(HOSTILE_FLAT ${HOSTILE_DIR}/flat.csv)
add_test(NAME app_hostile_flat_fixture
  COMMAND sh -c "$<TARGET_FILE:magvis> simulate ${PROJECT_SOURCE_DIR}/scenarios/default.yaml -q --duration 20 -o ${HOSTILE_DIR}/flat_map.h5 --magnav ${HOSTILE_FLAT}")
set_tests_properties(app_hostile_flat_fixture PROPERTIES LABELS integration FIXTURES_SETUP hostile_flat)
function(hostile_flat name edit)
  add_test(NAME ${name}
    COMMAND sh -c "F=${HOSTILE_DIR}/${name}.csv; ${edit} || exit 1; $<TARGET_FILE:magvis> run $F --map ${HOSTILE_DIR}/flat_map.h5 -o ${HOSTILE_DIR}/${name}_out 2>&1; rc=$?; rm -f $F; echo exit $rc")
  set_tests_properties(${name} PROPERTIES LABELS integration FIXTURES_REQUIRED hostile_flat
    PASS_REGULAR_EXPRESSION "${ARGN}")
endfunction()
set(TT_ROW "awk -F, -v v=VALUE 'BEGIN{OFS=\",\"} NR==ROW{$1=v} {print}' ${HOSTILE_FLAT} > $F")
string(REPLACE "ROW" "2" TT_ROW0 "${TT_ROW}")
hostile_flat(app_run_flat_counts_a_duplicated_first_row "(head -2 ${HOSTILE_FLAT}; tail -n +2 ${HOSTILE_FLAT}) > $F"
  "ins_solution  fused 201, duplicate 1\n.*exit 0")
hostile_flat(app_run_flat_counts_every_row_duplicated "(head -1 ${HOSTILE_FLAT}; tail -n +2 ${HOSTILE_FLAT} | awk '{print; print}') > $F"
  "ins_solution  fused 201, duplicate 201\n.*exit 0")
hostile_flat(app_run_flat_refuses_rows_in_reverse_order "(head -1 ${HOSTILE_FLAT}; tail -n +2 ${HOSTILE_FLAT} | tac) > $F"
  "app_run_flat_refuses_rows_in_reverse_order.csv: 'tt' runs backwards, from 20 s in row 0 to 0 s in row 200.*exit 2")
hostile_flat(app_run_flat_refuses_a_10_ns_time_step "(head -2 ${HOSTILE_FLAT}; sed -n 3p ${HOSTILE_FLAT} | awk -F, 'BEGIN{OFS=\",\"} {$1=1e-08; print}') > $F"
  "'tt': the INS period \\(the median time step\\) is 1e-08 s, a rate of 1e\\+08 Hz[^\n]*10000 Hz.*exit 2")
string(REPLACE "VALUE" "NaN" TT_NAN "${TT_ROW0}")
hostile_flat(app_run_flat_refuses_a_nan_first_time "${TT_NAN}"
  "app_run_flat_refuses_a_nan_first_time.csv: 'tt' row 0: nan is not a time \\(finite seconds within ±1e\\+09 s\\).*exit 2")
string(REPLACE "ROW" "52" TT_ROW50 "${TT_ROW}")
string(REPLACE "VALUE" "1e30" TT_HUGE "${TT_ROW50}")
hostile_flat(app_run_flat_refuses_a_time_of_1e30_s "${TT_HUGE}"
  "'tt' row 50: 1e\\+30 is not a time \\(finite seconds within ±1e\\+09 s\\).*exit 2")
# Run options that become times must be times (1e30 s was rounded to INT64_MIN).
add_test(NAME app_run_refuses_an_option_time_of_1e30_s
  COMMAND sh -c "$<TARGET_FILE:magvis> run ${HOSTILE_DIR}/flat_map.h5 --fixes-until 1e30 -o ${HOSTILE_DIR}/option_out 2>&1; echo exit $?")
set_tests_properties(app_run_refuses_an_option_time_of_1e30_s PROPERTIES LABELS integration FIXTURES_REQUIRED hostile_flat
  PASS_REGULAR_EXPRESSION "--fixes-until 1e\\+30: expected a time in seconds within ±1e9 s
exit 2")
# --map FLIGHT.h5 (a magvis-flight file) is its own map for every command:
# run of a magvis-flight file (it was refused: "dataset 'xx' not found"),
# run of a flat file (above), serve and map info.
add_test(NAME app_map_option_takes_a_flight_file_everywhere
  COMMAND sh -c "F=${HOSTILE_DIR}/flat_map.h5; $<TARGET_FILE:magvis> run $F --map $F -o ${HOSTILE_DIR}/flight_as_map_out 2>&1; echo run exit $?; $<TARGET_FILE:magvis> map info $F; echo info exit $?")
set_tests_properties(app_map_option_takes_a_flight_file_everywhere PROPERTIES LABELS integration FIXTURES_REQUIRED hostile_flat
  PASS_REGULAR_EXPRESSION "imu +fused 8000\n.*run exit 0\n.*format +magvis-flight file \\(its own map, /map\\).*info exit 0")
hostile_flat(app_run_flat_names_the_missing_tt "cut -d, -f2- ${HOSTILE_FLAT} > $F"
  "app_run_flat_names_the_missing_tt.csv: not a flight `magvis run` reads: not a magvis-flight file \\(not HDF5\\), and not a MagNav.jl/SGL flat flight: no column 'tt' \\(time \\[s\\]\\).*exit 2")
hostile_flat(app_run_flat_reads_a_csv_with_a_utf8_bom "(printf '\\357\\273\\277'; cat ${HOSTILE_FLAT}) > $F"
  "ins_solution  fused 201\n.*exit 0")


# `magvis simulate`: bit-identical output for the same seed; the MagNav.jl
# export of the default scenario's calibration box calibrates; malformed
# scenarios list every problem.
set(SIM_CLI_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli_sim)
file(MAKE_DIRECTORY ${SIM_CLI_DIR})
set(DEFAULT_SCENARIO ${PROJECT_SOURCE_DIR}/scenarios/default.yaml)
add_test(NAME app_simulate_is_deterministic
  COMMAND sh -c "$<TARGET_FILE:magvis> simulate ${DEFAULT_SCENARIO} -o ${SIM_CLI_DIR}/a.h5 --duration 60 -q && $<TARGET_FILE:magvis> simulate ${DEFAULT_SCENARIO} -o ${SIM_CLI_DIR}/b.h5 --duration 60 -q && cmp ${SIM_CLI_DIR}/a.h5 ${SIM_CLI_DIR}/b.h5 && $<TARGET_FILE:magvis> simulate ${DEFAULT_SCENARIO} -o ${SIM_CLI_DIR}/c.h5 --duration 60 -q --seed 2 && ! cmp -s ${SIM_CLI_DIR}/a.h5 ${SIM_CLI_DIR}/c.h5 && echo deterministic")
set_tests_properties(app_simulate_is_deterministic PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "samples      imu 24000, truth 24001, scalar mag 601.*deterministic")
add_test(NAME app_simulate_calibration_box_export
  COMMAND sh -c "out=$($<TARGET_FILE:magvis> simulate ${DEFAULT_SCENARIO} -o ${SIM_CLI_DIR}/box.h5 --magnav ${SIM_CLI_DIR}/box_magnav.h5 --duration 730 -q) || exit 1; seg=$(echo \"$out\" | sed -n 's/^item 1 *calibration_box: \\([0-9.]*\\) \\.\\. \\([0-9.]*\\) s$/\\1:\\2/p'); echo \"box segment $seg\"; $<TARGET_FILE:magvis> calibrate ${SIM_CLI_DIR}/box_magnav.h5 --segment \"$seg\" -o ${SIM_CLI_DIR}/box.yaml && $<TARGET_FILE:magvis> calibrate ${SIM_CLI_DIR}/box.h5 --segment \"$seg\" -o ${SIM_CLI_DIR}/box2.yaml")
set_tests_properties(app_simulate_calibration_box_export PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "box segment [0-9.]+:[0-9.]+.*improvement    ([2-9][0-9]|[1-9][0-9][0-9]+)\\.[0-9]+\n.*improvement    ([2-9][0-9]|[1-9][0-9][0-9]+)\\.[0-9]+\n")
file(WRITE ${SIM_CLI_DIR}/bad.yaml "seed: -3\ntrajectory:\n  rate_Hz: 400\n  items:\n    - {type: waypoint, north_m: 1000, east_m: 0, lapz: 2}\n    - {type: survey, north_m: 0}\nimu:\n  grade: superb\nbaro:\n  rate_Hz: 7\n")
add_test(NAME app_simulate_lists_every_scenario_error
  COMMAND sh -c "$<TARGET_FILE:magvis> simulate ${SIM_CLI_DIR}/bad.yaml -o ${SIM_CLI_DIR}/bad.h5 2>&1; test $? -eq 2")
set_tests_properties(app_simulate_lists_every_scenario_error PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "seed.*\n.*lapz.*\n.*items\\[1\\].*\n.*superb.*\n.*baro.rate_Hz")

# A rate of 1e9 Hz and a start at the pole are refused naming the key and the
# value; a flight plan of 1e9 s is refused before anything is written, with
# its estimated IMU samples (it wrote for ever).
file(WRITE ${SIM_CLI_DIR}/rate.yaml "trajectory:\n  rate_Hz: 1e9\n  start_lat_deg: 90\n")
file(WRITE ${SIM_CLI_DIR}/long.yaml "trajectory:\n  items:\n    - {type: straight, duration_s: 1e9}\n")
add_test(NAME app_simulate_refuses_unbounded_rates_poles_and_flights
  COMMAND sh -c "$<TARGET_FILE:magvis> simulate ${SIM_CLI_DIR}/rate.yaml -o ${SIM_CLI_DIR}/rate.h5 2>&1; echo exit $?; rm -f ${SIM_CLI_DIR}/long.h5; $<TARGET_FILE:magvis> simulate ${SIM_CLI_DIR}/long.yaml -o ${SIM_CLI_DIR}/long.h5 2>&1; echo exit $?; test -e ${SIM_CLI_DIR}/long.h5 || echo nothing written")
set_tests_properties(app_simulate_refuses_unbounded_rates_poles_and_flights PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "trajectory.rate_Hz[^\n]*1e\\+09.*trajectory.start_lat_deg[^\n]*90.*exit 2\n.*would fly [0-9.e+]+ s \\(the flight plan\\) at 400 Hz \\(trajectory.rate_Hz\\): [0-9.e+]+ IMU samples, about [0-9.e+]+ GB of /imu alone; at most 1e\\+08 IMU samples are simulated\nexit 2\nnothing written")

# `magvis demo` on the first 900 s (GNSS is lost at ~718 s): the table, the
# files, and metre-level accuracy with position fixes.
add_test(NAME app_demo_short
  COMMAND sh -c "$<TARGET_FILE:magvis> demo --duration 900 -o ${SIM_CLI_DIR}/demo && test -s ${SIM_CLI_DIR}/demo/summary.json && grep -q '\"drms_m\"' ${SIM_CLI_DIR}/demo/summary.json && test -s ${SIM_CLI_DIR}/demo/solution.csv && test `wc -l < ${SIM_CLI_DIR}/demo/errors.csv` -eq 902 && test `wc -l < ${SIM_CLI_DIR}/demo/mag_only/solution.csv` -eq 9001 && head -1 ${SIM_CLI_DIR}/demo/mag_only/errors.csv | grep -q '^t_s,err_n_m,err_e_m,sigma_n_m,sigma_e_m,crlb_sigma_n_m,crlb_sigma_e_m,ins_err_h_m$' && grep -c ',1$' ${SIM_CLI_DIR}/demo/mag_only/innovations.csv | grep -q '^1[0-9][0-9][0-9]$' && test `wc -l < ${SIM_CLI_DIR}/demo/vision.csv` -eq 902 && echo files-ok")
set_tests_properties(app_demo_short PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "improvement ratio ([2-9][0-9]|[1-9][0-9][0-9]+)\\.[0-9].*mag \\+ vision +[0-9]\\.[0-9] .*vision: 901 frames.*files-ok")
# The same with the simulator's stand-in fixes instead of the camera: metre-level accuracy after the loss.
add_test(NAME app_demo_short_stand_in
  COMMAND sh -c "$<TARGET_FILE:magvis> demo --duration 900 --fixes stand-in --no-report -o ${SIM_CLI_DIR}/demo_stand_in && ! test -e ${SIM_CLI_DIR}/demo_stand_in/vision.csv && echo files-ok")
set_tests_properties(app_demo_short_stand_in PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "mag \\+ fixes +[0-4]\\.[0-9] .*files-ok")

# `magvis run` replays a simulated flight: in-flight calibration on the box,
# the level fixed against the map, then magnetometer-only navigation.
# `magvis run --vision`: the flight's camera frames re-rendered from its truth
# and located; after --fixes-until the camera's fixes replace the recorded ones.
add_test(NAME app_run_vision
  COMMAND sh -c "$<TARGET_FILE:magvis> simulate ${DEFAULT_SCENARIO} -o ${SIM_CLI_DIR}/run_v.h5 --duration 240 -q >/dev/null && $<TARGET_FILE:magvis> run ${SIM_CLI_DIR}/run_v.h5 --vision --no-mag --fixes-until 60 -o ${SIM_CLI_DIR}/run_v_out && test `wc -l < ${SIM_CLI_DIR}/run_v_out/vision.csv` -eq 241 && grep -q '\"vision\": {' ${SIM_CLI_DIR}/run_v_out/summary.json && echo files-ok")
set_tests_properties(app_run_vision PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "vision: 240 frames, [0-9]+ fixes accepted.*fix error 1-sigma 0\\.[0-9]+ m per axis.*the filter fused [1-9][0-9]+, gated 0.*not used.*files-ok")
add_test(NAME app_run_replays_a_simulated_flight
  COMMAND sh -c "$<TARGET_FILE:magvis> simulate ${DEFAULT_SCENARIO} -o ${SIM_CLI_DIR}/run.h5 --duration 900 -q >/dev/null && $<TARGET_FILE:magvis> run ${SIM_CLI_DIR}/run.h5 --calibrate 284.1:718.1 --mag-from 718.1 --fixes-until 718.1 -o ${SIM_CLI_DIR}/run_out && test -s ${SIM_CLI_DIR}/run_out/summary.json && echo files-ok")
set_tests_properties(app_run_replays_a_simulated_flight PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "imu +fused 360000\n.*scalar_mag +fused 1[78][0-9][0-9],.*accuracy +DRMS [0-9]\\.[0-9]+ m.*files-ok")

# `magvis report`: plots through gnuplot (skipped without it), the KML, the
# refusals; through writeReport and through the command line.
magvis_test(app_report_test SOURCES app/report_test.cpp DEPS magvis::eval magvis_test_support LABELS integration)
add_dependencies(app_report_test magvis)
target_compile_definitions(app_report_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>")

# `magvis run` on MagNav.jl / SGL flat files with an INS solution: open loop,
# MagnavCompat, the SGL convention, bad rows counted.
# (label heavy, an integration test of whole simulated flights through the command line; the
# sanitizer pass of .ci/run leaves them out, their code is covered there by the
# unit tests of the reader and the engine)
magvis_test(app_run_flat_test SOURCES app/run_flat_test.cpp DEPS magvis::io magvis_test_support
  LABELS heavy)
add_dependencies(app_run_flat_test magvis)
target_compile_definitions(app_run_flat_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
  MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# `magvis replay` → `magvis serve` over loopback for 60 s at 1x against `magvis
# run` of the same file (the real-time acceptance), and malformed datagrams.
magvis_test(app_serve_replay_test SOURCES app/serve_replay_test.cpp DEPS magvis::io magvis::net magvis_test_support
  LABELS heavy RUN_SERIAL)
add_dependencies(app_serve_replay_test magvis)
target_compile_definitions(app_serve_replay_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
  MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The soak: serve under injected faults over loopback, one 300 s fault cycle
# at 20x real time; the hour at 10x is `slow` (scripts/soak.sh runs either).
foreach(variant soak soak_hour)
  set(soak_label heavy)
  if(variant STREQUAL soak_hour)
    set(soak_label slow)
  endif()
  magvis_test(app_${variant}_test SOURCES app/soak_test.cpp DEPS magvis::net magvis::io magvis::geo magvis_test_support
    LABELS ${soak_label} RUN_SERIAL)
  add_dependencies(app_${variant}_test magvis)
  target_compile_definitions(app_${variant}_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
    MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" $<$<STREQUAL:${variant},soak_hour>:MAGVIS_SOAK_HOUR>)
endforeach()

# `magvis replay` and `magvis serve` on hostile input: a sample or a log event
# stamped a year ahead, a sequence number jumping to 2^62, unbounded options,
# URLs with quotes; a 2 s flight, each command under `timeout` (seconds).
magvis_test(app_serve_hostile_test SOURCES app/serve_hostile_test.cpp DEPS magvis::io magvis::net magvis_test_support
  LABELS integration)
add_dependencies(app_serve_hostile_test magvis)
target_compile_definitions(app_serve_hostile_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
  MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# `magvis demo` with the camera over the hour: the vision acceptance (about a
# minute; heavy like the other whole-flight command-line tests).
magvis_test(app_demo_vision_test SOURCES app/demo_vision_test.cpp DEPS magvis_test_support LABELS heavy)
add_dependencies(app_demo_vision_test magvis)
target_compile_definitions(app_demo_vision_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>")
# The same acceptance over 20 seeds, and the ideal world's beside it: two
# flights at a time, 40-50 minutes each on two cores.
find_package(nlohmann_json 3.10 REQUIRED)
magvis_test(app_demo_vision_seeds_test SOURCES app/demo_vision_seeds_test.cpp
  DEPS magvis_test_support nlohmann_json::nlohmann_json LABELS slow)
add_dependencies(app_demo_vision_seeds_test magvis)
target_compile_definitions(app_demo_vision_seeds_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
  MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The vision tools end to end on the default scenario's imagery: export a
# reference window (PNG + world file), build its landmark database, render a
# frame from a known pose with its calibration file, and locate it within 1 m.
set(VISION_CLI_DIR ${CMAKE_CURRENT_BINARY_DIR}/cli_vision)
file(MAKE_DIRECTORY ${VISION_CLI_DIR})
add_test(NAME app_vision_tools
  COMMAND sh -c "M=$<TARGET_FILE:magvis> D=${VISION_CLI_DIR} S=${PROJECT_SOURCE_DIR}/scenarios/ideal.yaml; $M vision reference $S --centre 7500,5500 --size 3000,3000 -o $D/ref.png && $M vision build-db $D/ref.png -o $D/lm.h5 && $M vision info $D/lm.h5 && P=$($M vision frame $S --at 7000,6000,400 --attitude 2,1,10 -o $D/f.png | sed -n 's/^pose *\\([0-9.-]*\\), \\([0-9.-]*\\) deg, \\([0-9.]*\\) m.*/\\1,\\2,\\3/p') && $M vision locate $D/f.png --db $D/lm.h5 --prior $P --attitude 2,1,10 --tilt-sigma 0.01 --sigma 10 --camera $D/f.yaml --lever-arm 1,0,0.5 --matcher features")
set_tests_properties(app_vision_tools PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "tiles +6 x 6 of 512 pixels.*landmarks +[0-9]+ \\(orb\\).*outcome +accepted.*correlation not_tried.*fix by pnp.*from prior +N -?0\\.[0-9]+ m, E -?0\\.[0-9]+ m")
# The default scenario: the camera's world another epoch of the reference,
# over hills (the reference exported with its DEM, .h5): the correlator
# locates the frame with the reference's pixels the database holds (the
# image it was built from removed first).
add_test(NAME app_vision_tools_another_epoch
  COMMAND sh -c "M=$<TARGET_FILE:magvis> D=${VISION_CLI_DIR}/epoch; mkdir -p $D && $M vision reference --centre 7500,5500 --size 3000,3000 -o $D/ref.h5 && $M vision build-db $D/ref.h5 -o $D/lm.h5 && rm $D/ref.h5 && P=$($M vision frame --at 7000,6000,400 --attitude 2,1,10 -o $D/f.png | sed -n 's/^pose *\\([0-9.-]*\\), \\([0-9.-]*\\) deg, \\([0-9.]*\\) m.*/\\1,\\2,\\3/p') && $M vision locate $D/f.png --db $D/lm.h5 --prior $P --attitude 2,1,10 --tilt-sigma 0.01 --sigma 10 --camera $D/f.yaml --lever-arm 1,0,0.5")
set_tests_properties(app_vision_tools_another_epoch PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "relief +the window's DEM is in the file.*pixels +stored, tile by tile.*outcome +accepted.*correlation accepted.*reference .*epoch/lm.h5 \\(its pixels\\).*fix by correlation.*from prior +N -?[0-4]\\.[0-9]+ m, E -?[0-4]\\.[0-9]+ m")
# A database built without the pixels: the correlator reads the image it
# was built from, beside it.
add_test(NAME app_vision_locate_without_stored_pixels
  COMMAND sh -c "M=$<TARGET_FILE:magvis> D=${VISION_CLI_DIR} S=${PROJECT_SOURCE_DIR}/scenarios/ideal.yaml; $M vision build-db $D/ref.png -o $D/lm0.h5 --no-pixels && $M vision info $D/lm0.h5 && P=$($M vision frame $S --at 7000,6000,400 --attitude 2,1,10 -o $D/f0.png | sed -n 's/^pose *\\([0-9.-]*\\), \\([0-9.-]*\\) deg, \\([0-9.]*\\) m.*/\\1,\\2,\\3/p') && $M vision locate $D/f0.png --db $D/lm0.h5 --prior $P --attitude 2,1,10 --tilt-sigma 0.01 --sigma 10 --camera $D/f0.yaml --lever-arm 1,0,0.5 --matcher correlation")
set_tests_properties(app_vision_locate_without_stored_pixels PROPERTIES LABELS integration DEPENDS app_vision_tools
  PASS_REGULAR_EXPRESSION "pixels +not stored \\(--no-pixels.*pixels +not stored\n.*outcome +accepted.*reference .*/ref.png\\).*fix by correlation")
add_test(NAME app_vision_locate_declines_far_prior
  COMMAND sh -c "M=$<TARGET_FILE:magvis> D=${VISION_CLI_DIR}; $M vision frame --at 7000,6000,400 -o $D/g.png >/dev/null && $M vision locate $D/g.png --db $D/lm.h5 --prior 39.06,-95.40,400 --sigma 3000 --camera $D/g.yaml; test $? -eq 3")
set_tests_properties(app_vision_locate_declines_far_prior PROPERTIES LABELS integration DEPENDS app_vision_tools
  PASS_REGULAR_EXPRESSION "outcome +prior_too_wide")
add_test(NAME app_vision_build_db_names_missing_world_file
  COMMAND sh -c "M=$<TARGET_FILE:magvis> D=${VISION_CLI_DIR}; cp $D/f.png $D/noworld.png && $M vision build-db $D/noworld.png -o $D/x.h5; test $? -eq 2 && test ! -e $D/x.h5 && echo refused-ok")
set_tests_properties(app_vision_build_db_names_missing_world_file PROPERTIES LABELS integration DEPENDS app_vision_tools
  PASS_REGULAR_EXPRESSION "noworld.png: no world file beside the image \\(tried .*noworld.pgw.*refused-ok")

# `magvis run`, `demo`, `simulate`, `convert` stopped by SIGINT/SIGTERM: exit
# status 3, whole files marked incomplete, no stale summary.json.
magvis_test(app_interrupt_test SOURCES app/interrupt_test.cpp DEPS magvis::io magvis_test_support
  LABELS integration)
add_dependencies(app_interrupt_test magvis)
target_compile_definitions(app_interrupt_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
  MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# `magvis calibrate` measures the level over the map; `run --tl` seeds the
# magnetometer bias with it.
magvis_test(app_calibrate_level_test SOURCES app/calibrate_level_test.cpp DEPS magvis::config magvis_test_support
  LABELS integration)
add_dependencies(app_calibrate_level_test magvis)
target_compile_definitions(app_calibrate_level_test PRIVATE MAGVIS_EXE="$<TARGET_FILE:magvis>"
  MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# magvis map grid: a 3 km survey of a plane field (awk), lines offset by 0, 2 and 4 nT: the
# levelling explains the crossings, the grid is written with its 1σ.
add_test(NAME app_map_grid_levels_and_grids
  COMMAND sh -c "awk 'BEGIN { print \"line,lat,lon,alt,f\"; for (k = 0; k < 8; ++k) for (y = 0; y <= 3000; y += 20) { x = 100 + 400 * k; printf \"%d,%.10f,%.10f,300,%.6f\\n\", 1001 + k, 39 + y / 111000, -95.5 + x / 86300, 0.01 * x + 0.02 * y + 2 * (k % 3) } for (t = 0; t < 2; ++t) for (x = 0; x <= 3000; x += 20) { y = 300 + 2000 * t; printf \"%d,%.10f,%.10f,300,%.6f\\n\", 2001 + t, 39 + y / 111000, -95.5 + x / 86300, 0.01 * x + 0.02 * y } }' > ${MAP_CLI_DIR}/lines.csv && $<TARGET_FILE:magvis> map grid ${MAP_CLI_DIR}/lines.csv -o ${MAP_CLI_DIR}/lines_map.h5 --field f --cell 100 && $<TARGET_FILE:magvis> map info ${MAP_CLI_DIR}/lines_map.h5")
set_tests_properties(app_map_grid_levels_and_grids PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "levelling +16 crossings, difference RMS [0-9.]+ nT before, 0\\.00[0-9] nT after.*wrote .*lines_map\\.h5: 31 x 31 cells of 100\\.[0-9]+ m north, 100\\.[0-9]+ m east at 300\\.0 m.*sigma")
add_test(NAME app_map_grid_names_a_missing_field
  COMMAND sh -c "printf 'line,lat,lon,alt\\n1,39,-95,300\\n' > ${MAP_CLI_DIR}/nofield.csv; $<TARGET_FILE:magvis> map grid ${MAP_CLI_DIR}/nofield.csv -o ${MAP_CLI_DIR}/x.h5 2>&1")
set_tests_properties(app_map_grid_names_a_missing_field PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "nofield\\.csv: no column 'mag_1_igrf' \\(the field to grid; choose another with --field\\)")
endif()  # MAGVIS_BUILD_APPS

# session: runs wired as a library.
magvis_test(session_vision_aid_test SOURCES session/vision_aid_test.cpp DEPS magvis::session)
magvis_test(session_map_tools_test SOURCES session/map_tools_test.cpp DEPS magvis::session)
magvis_test(session_session_test SOURCES session/session_test.cpp DEPS magvis::session magvis::config LABELS integration)
target_compile_definitions(session_session_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
magvis_test(session_run_flight_diurnal_test SOURCES session/run_flight_diurnal_test.cpp
  DEPS magvis::session magvis::config LABELS integration)
target_compile_definitions(session_run_flight_diurnal_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The Monte Carlo over two seeds as a smoke test; the 20-seed acceptance is slow.
magvis_test(session_monte_carlo_smoke_test SOURCES session/monte_carlo_test.cpp DEPS magvis::session magvis::config
  LABELS heavy)
target_compile_definitions(session_monte_carlo_smoke_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
magvis_test(session_monte_carlo_slow_test SOURCES session/monte_carlo_test.cpp DEPS magvis::session magvis::config
  LABELS slow)
target_compile_definitions(session_monte_carlo_slow_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MAGVIS_MONTE_CARLO_SLOW)
# The command-line tools as library calls: the vision tools on the default
# scenario's imagery, the Tolles-Lawson fit and compensation of a flight file.
magvis_test(session_vision_tools_test SOURCES session/vision_tools_test.cpp DEPS magvis::session magvis::config
  PREFIX session. LABELS integration)
target_compile_definitions(session_vision_tools_test PRIVATE MAGVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# build-db on GeoTIFF orthophotos: a UTM GeoTIFF builds the database of the PNG with its world file.
magvis_test(session_vision_geotiff_test SOURCES session/vision_geotiff_test.cpp DEPS magvis::session magvis_test_support
  PREFIX session.)
magvis_test(session_compensation_tools_test SOURCES session/compensation_tools_test.cpp DEPS magvis::session magvis_test_support
  PREFIX session.)
# The map stack's cost, estimated before it is built (serve --max-alt).
magvis_test(session_map_stack_cost_test SOURCES session/map_stack_cost_test.cpp DEPS magvis::session PREFIX session.)

# vision: camera model, georeference, reference imagery, landmark tiles, fixes.
magvis_test(vision_camera_test SOURCES vision/camera_test.cpp DEPS magvis::vision PREFIX vision.)
magvis_test(vision_georef_test SOURCES vision/georef_test.cpp DEPS magvis::vision PREFIX vision.)
magvis_test(vision_reference_test SOURCES vision/reference_test.cpp DEPS magvis::vision PREFIX vision.)
magvis_test(vision_correlator_test SOURCES vision/correlator_test.cpp DEPS magvis::vision PREFIX vision.)
magvis_test(vision_gdal_imagery_test SOURCES vision/gdal_imagery_test.cpp DEPS magvis::vision magvis_test_support
  PREFIX vision.)
magvis_test(vision_landmarks_test SOURCES vision/landmarks_test.cpp DEPS magvis::vision PREFIX vision.)
magvis_test(vision_fix_estimator_test SOURCES vision/fix_estimator_test.cpp DEPS magvis::vision PREFIX vision. LABELS integration)
magvis_test(vision_fix_worker_test SOURCES vision/fix_worker_test.cpp DEPS magvis::vision PREFIX vision. LABELS integration)

# net: wire codec, sequence accounting, transports (loopback and in-process
# only), LCM log files; the datagram decoder's fuzzer (slow: a minute).
magvis_test(net_codec_test SOURCES net/codec_test.cpp DEPS magvis::net PREFIX net.)
magvis_test(net_receiver_source_test SOURCES net/receiver_source_test.cpp DEPS magvis::net PREFIX net.)
magvis_test(net_sequence_test SOURCES net/sequence_test.cpp DEPS magvis::net PREFIX net.)
magvis_test(net_pacer_test SOURCES net/pacer_test.cpp DEPS magvis::net PREFIX net.)
magvis_test(net_fault_injector_test SOURCES net/fault_injector_test.cpp DEPS magvis::net PREFIX net.)
magvis_test(net_transport_test SOURCES net/transport_test.cpp DEPS magvis::net PREFIX net. LABELS integration)
magvis_test(net_log_test SOURCES net/log_test.cpp DEPS magvis::net PREFIX net.)
add_test(NAME net.fuzz_datagram COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh datagram 60)
set_tests_properties(net.fuzz_datagram PROPERTIES LABELS slow TIMEOUT 1800)
if(MAGVIS_FUZZ)
  add_subdirectory(fuzz)
endif()
