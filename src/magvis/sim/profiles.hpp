#pragma once
// Ready-made flight profiles used by the INS demo and the tests.
#include "magvis/sim/kinematic_trajectory.hpp"

namespace magvis::sim {

/// Stationary, level, heading north at `start` for `duration_s`.
FlightProfile stationaryProfile(const geo::Lla& start, double duration_s);

/// 10 minutes at 100 m/s: straight and level, a 2 g coordinated turn
/// (bank 60°) through ~3 turns, straight, a 5° climb, level off, another 2 g
/// turn the other way, straight.
FlightProfile turnAndClimbProfile(const geo::Lla& start);

}  // namespace magvis::sim
