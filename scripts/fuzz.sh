#!/usr/bin/env bash
# Fuzzes the datagram decoder with libFuzzer (clang-14 + libclang-rt-14-dev,
# installed by scripts/setup.sh) under AddressSanitizer and UBSan.
#   scripts/fuzz.sh [SECONDS]     default 60
# Configures build-fuzz/ (its own tree, clang), builds only fuzz_datagram,
# runs it for SECONDS on a seed corpus of valid datagrams, and exits non-zero
# if it finds a crash (the reproducer is left in build-fuzz/fuzz/).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
build=build-fuzz
cxx="$(command -v clang++-14 || command -v clang++)"
cc="$(command -v clang-14 || command -v clang)"

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  -DMAGVIS_FUZZ=ON -DMAGVIS_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j2 --target fuzz_datagram fuzz_datagram_seeds

work="$build/fuzz"
mkdir -p "$work/corpus"
"$build/tests/fuzz/fuzz_datagram_seeds" "$work/corpus"
cd "$work"
# -max_total_time bounds the run; a crash ends it with a non-zero status.
exec "../tests/fuzz/fuzz_datagram" -max_total_time="$seconds" -print_final_stats=1 corpus
