#!/usr/bin/env bash
# Fuzzes magvis's readers with libFuzzer (clang-14 + libclang-rt-14-dev,
# installed by scripts/setup.sh) under AddressSanitizer and UBSan.
#   scripts/fuzz.sh [TARGET|all] [SECONDS]   default: all, 60 s per target
#   scripts/fuzz.sh SECONDS                  the datagram decoder alone (as before)
# Configures build-fuzz/ (its own tree, clang), builds only the fuzzers asked
# for and their seed writers, writes a seed corpus of valid inputs for each
# (made by magvis's own writers), runs each for SECONDS in turn and exits
# non-zero if any found a crash, a leak, an out-of-memory or a timeout. Each
# target works in build-fuzz/fuzz/TARGET/ (corpus/ kept between runs, log
# fuzz.log, reproducers crash-*, leak-*, oom-*, timeout-*). Extra libFuzzer
# flags: FUZZ_ARGS="-jobs=2 ...".
set -euo pipefail
cd "$(dirname "$0")/.."

targets_all=(datagram map_h5 map_csv map_gdal flight_h5 flight_flat flight_csv xyz yaml tl calibration world lcm_log)

usage() {
  cat <<EOF
usage: scripts/fuzz.sh [TARGET|all] [SECONDS]
       scripts/fuzz.sh SECONDS      (datagram only)
TARGET: ${targets_all[*]}
Runs each fuzzer for SECONDS (default 60) from a seed corpus in
build-fuzz/fuzz/TARGET/corpus; exits 1 on a finding and prints the
reproducer's path (replay: build-fuzz/tests/fuzz/fuzz_TARGET REPRODUCER).
EOF
}

case "${1:-all}" in
  -h | --help) usage; exit 0 ;;
esac
if [[ "${1:-}" =~ ^[0-9]+$ ]]; then
  targets=(datagram)
  seconds="$1"
else
  what="${1:-all}"
  seconds="${2:-60}"
  if [[ "$what" == all ]]; then
    targets=("${targets_all[@]}")
  elif [[ " ${targets_all[*]} " == *" ${what#fuzz_} "* ]]; then
    targets=("${what#fuzz_}")
  else
    echo "fuzz.sh: unknown target '$what'" >&2
    usage >&2
    exit 2
  fi
fi
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || ((seconds == 0)); then
  echo "fuzz.sh: SECONDS must be a positive whole number, got '$seconds'" >&2
  exit 2
fi

build=build-fuzz
cxx="$(command -v clang++-14 || command -v clang++)"
cc="$(command -v clang-14 || command -v clang)"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  -DMAGVIS_FUZZ=ON -DMAGVIS_BUILD_BENCH=OFF >/dev/null
build_targets=()
for t in "${targets[@]}"; do
  build_targets+=("fuzz_$t")
  if [[ "$t" == datagram ]]; then build_targets+=(fuzz_datagram_seeds); else need_seeds=1; fi
done
[[ -n "${need_seeds:-}" ]] && build_targets+=(fuzz_seeds)
cmake --build "$build" -j2 --target "${build_targets[@]}"

bin="$PWD/$build/tests/fuzz"
# Leaks inside HDF5's own error paths on corrupt files are not magvis's
# (tests/fuzz/lsan.supp says why).
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# An allocation no machine can give (HDF5 and netCDF take sizes of 10^11 bytes
# and more from a corrupt file's metadata) returns NULL, as in a release
# build, where the library reports it ("memory allocation failed") and magvis
# refuses the file; AddressSanitizer would abort instead.
export ASAN_OPTIONS="allocator_may_return_null=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
found=()
summary=()
for t in "${targets[@]}"; do
  work="$PWD/$build/fuzz/$t"
  mkdir -p "$work/corpus"
  if [[ "$t" == datagram ]]; then
    "$bin/fuzz_datagram_seeds" "$work/corpus"
  else
    "$bin/fuzz_seeds" "$t" "$work/corpus"
  fi
  # The repository's own scenario files are good YAML seeds too.
  [[ "$t" == yaml ]] && cp scenarios/*.yaml "$work/corpus/"
  # slow-unit-* files (an input that took over 10 s) are reported, not findings.
  before="$(ls "$work" | grep -E '^(crash|leak|oom|timeout)-' || true)"
  echo "== fuzz_$t for ${seconds} s (log: $work/fuzz.log)"
  status=0
  # -max_total_time bounds the run; a finding ends it with a non-zero status.
  # A finding is a crash, a hang (30 s), a leak or resident memory over
  # 6 GiB, not a large allocation left untouched: HDF5 1.10 allocates the
  # length a variable-length string declares (up to 4 GiB; H5T__conv_vlen)
  # and netCDF the sizes a header declares, before reading them and failing
  # on the file, which a release build survives in a few MiB. Allocations up
  # to the sanitizer's 1 TiB are let through (larger ones return NULL).
  # shellcheck disable=SC2086
  (cd "$work" && "$bin/fuzz_$t" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=6144 -malloc_limit_mb=1048576 \
    -print_final_stats=1 -artifact_prefix="$work/" ${FUZZ_ARGS:-} corpus >fuzz.log 2>&1) || status=$?
  done_line="$(grep -E '^#[0-9]+[[:space:]]+DONE' "$work/fuzz.log" | tail -1 || true)"
  eps="$(sed -n 's/^stat::average_exec_per_sec:[[:space:]]*//p' "$work/fuzz.log" | tail -1)"
  summary+=("fuzz_$t: ${done_line:-no DONE line} exec/s ${eps:-?} status $status")
  after="$(ls "$work" | grep -E '^(crash|leak|oom|timeout)-' || true)"
  new="$(comm -13 <(echo "$before" | sort) <(echo "$after" | sort) | grep -v '^$' || true)"
  if ((status != 0)) || [[ -n "$new" ]]; then
    tail -n 40 "$work/fuzz.log"
    for r in $new; do
      echo "fuzz.sh: fuzz_$t finding: $work/$r  (replay: $bin/fuzz_$t $work/$r)"
      found+=("$work/$r")
    done
    [[ -n "$new" ]] || found+=("fuzz_$t: exit status $status, see $work/fuzz.log")
  fi
done
printf '%s\n' "${summary[@]}"
if ((${#found[@]})); then
  printf 'fuzz.sh: finding: %s\n' "${found[@]}" >&2
  exit 1
fi
