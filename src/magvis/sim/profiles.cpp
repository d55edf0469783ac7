#include "magvis/sim/profiles.hpp"

#include "magvis/core/constants.hpp"

namespace magvis::sim {

FlightProfile stationaryProfile(const geo::Lla& start, double duration_s) {
  FlightProfile p;
  p.start = start;
  p.segments.push_back({duration_s, 0.0, 0.0, 0.0, 0.0});
  return p;
}

FlightProfile turnAndClimbProfile(const geo::Lla& start) {
  const double v = 100.0;
  const double bank = bankForLoadFactor(2.0);  // 60°
  const double climb = 5.0 * constants::kDegToRad;
  FlightProfile p;
  p.start = start;
  p.heading_rad = 30.0 * constants::kDegToRad;
  p.initial_speed_mps = v;
  p.segments = {
      {60.0, v, 0.0, 0.0, 5.0},      // straight and level
      {120.0, v, 0.0, bank, 5.0},    // 2 g right turn
      {60.0, v, 0.0, 0.0, 5.0},      // roll out
      {120.0, v, climb, 0.0, 10.0},  // climb at 5°
      {60.0, v, 0.0, 0.0, 10.0},     // level off
      {120.0, v, 0.0, -bank, 5.0},   // 2 g left turn
      {60.0, v, 0.0, 0.0, 5.0},      // straight
  };
  return p;
}

}  // namespace magvis::sim
