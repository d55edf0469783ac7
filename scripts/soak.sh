#!/usr/bin/env bash
# The soak of `magvis serve` (tests/app/soak_test.cpp): a simulated flight
# streamed by `magvis replay --faults` over loopback at a multiple of real
# time, with drops, reordering, duplicates, NaN bursts, IMU outages, samples
# stamped a day ahead and a clock stepped back, in cycles of 300 s of flight.
# Checks the accounting, the output's continuity, the resident memory and the
# error at the last position fix against the truth, and prints the latency
# p99 and the largest error per fault window.
#   scripts/soak.sh [DURATION_S] [SPEED]      default: 3600 s at 10x (6 min)
# Builds the release tree (build/) first.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then
  sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
cmake --preset release >/dev/null
cmake --build build -j2 --target magvis app_soak_hour_test
MAGVIS_SOAK_DURATION="${1:-3600}" MAGVIS_SOAK_SPEED="${2:-10}" exec build/tests/app_soak_hour_test
