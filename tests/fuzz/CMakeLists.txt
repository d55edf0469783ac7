# libFuzzer targets (clang only; scripts/fuzz.sh configures a build with
# MAGVIS_FUZZ=ON and -fsanitize=fuzzer-no-link,address,undefined for the libraries).
# One target per input family; fuzz_datagram_seeds and fuzz_seeds write their
# seed corpora.
function(magvis_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} magvis_warnings)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

magvis_fuzzer(datagram magvis::net)
magvis_fuzzer(map_h5 magvis::io)
magvis_fuzzer(map_csv magvis::io)
magvis_fuzzer(map_gdal magvis::io)
magvis_fuzzer(flight_h5 magvis::io magvis::config)
magvis_fuzzer(flight_flat magvis::io)
magvis_fuzzer(flight_csv magvis::io)
magvis_fuzzer(xyz magvis::io)
magvis_fuzzer(yaml magvis::config)
magvis_fuzzer(tl magvis::config)
magvis_fuzzer(calibration magvis::vision)
magvis_fuzzer(world magvis::vision)
magvis_fuzzer(lcm_log magvis::net)

add_executable(fuzz_datagram_seeds fuzz_datagram_seeds.cpp)
target_link_libraries(fuzz_datagram_seeds PRIVATE magvis::net magvis_warnings)
target_link_options(fuzz_datagram_seeds PRIVATE -fsanitize=address,undefined)
# The flight writer is compiled in rather than linking all of magvis::session.
add_executable(fuzz_seeds fuzz_seeds.cpp ${PROJECT_SOURCE_DIR}/src/magvis/session/flight_writers.cpp)
target_link_libraries(fuzz_seeds PRIVATE magvis::io magvis::sim magvis::config magvis::net magvis_warnings)
target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
