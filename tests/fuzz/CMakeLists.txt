# libFuzzer targets (clang only; scripts/fuzz.sh configures a build with
# MAGVIS_FUZZ=ON and -fsanitize=fuzzer-no-link,address,undefined for the libraries).
add_executable(fuzz_datagram fuzz_datagram.cpp)
target_link_libraries(fuzz_datagram PRIVATE magvis::net magvis_warnings)
target_compile_options(fuzz_datagram PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_datagram PRIVATE -fsanitize=fuzzer,address,undefined)
add_executable(fuzz_datagram_seeds fuzz_datagram_seeds.cpp)
target_link_libraries(fuzz_datagram_seeds PRIVATE magvis::net magvis_warnings)
target_link_options(fuzz_datagram_seeds PRIVATE -fsanitize=address,undefined)
