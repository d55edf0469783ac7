#pragma once
// Fault plan files (YAML) for `magvis replay --faults`: the faults a soak
// test injects into a stream (net/fault_injector.hpp).
//
//   format: magvis-faults
//   seed: 7                        # optional: which messages a fraction hits
//   faults:
//     - {kind: drop, from_s: 300, to_s: 360, fraction: 0.02}
//     - {kind: outage, from_s: 600, to_s: 602, sensors: [imu]}
//     - {kind: future, from_s: 900, to_s: 900.05, sensors: [scalar_mag], shift_s: 86400}
//
// kind: outage, drop, nan, future, clock_jump, delay, duplicate; from_s and
// to_s are required (flight time from the stream's start [s]); sensors
// defaults to every sample type (imu, scalar_mag, vector_mag, baro,
// position_fix, camera_frame), fraction to 1; shift_s is required by future,
// clock_jump and delay, and refused by the others.
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/net/fault_injector.hpp"

namespace magvis::config {

Result<net::FaultPlan> readFaultPlan(const std::string& path);

}  // namespace magvis::config
