#pragma once
// The magnetic world of a simulated scenario without a map file: the
// navigation map and, when the world is not the map, the crustal truth the
// magnetometer measures.
//  - Ideal (map.truth_spacing_m = 0): the map is synthesized from
//    map.synthetic and is the truth (model conformance).
//  - Finer truth (map.truth_spacing_m > 0): the truth is a crustal field of
//    map.synthetic's statistics on that grid, continued in 3-D
//    (sim/crustal_truth.hpp); the navigation map is its own grid at
//    map.synthetic.spacing_m sampled from it, unless
//  - a survey (map.survey.enabled): the map is made by a simulated
//    aeromagnetic survey of the truth (sim/survey_sim.hpp), levelled and
//    gridded with its per-cell 1σ (mag/gridding.hpp), as a real map is.
#include <memory>
#include <optional>
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/mag/gridding.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/sim/crustal_truth.hpp"
#include "magvis/sim/scenario.hpp"

namespace magvis::sim {

struct MagneticWorld {
  mag::Map map;                               ///< the navigation map
  std::shared_ptr<const CrustalTruth> truth;  ///< null: the map is the truth
  std::string source;                         ///< a line saying where the map came from
  std::optional<mag::GridReport> survey;      ///< the map maker's report (map.survey.enabled)
};

/// Errors name the scenario key (map.truth_spacing_m, map.survey.<key>).
Result<MagneticWorld> buildMagneticWorld(const Scenario& s);

}  // namespace magvis::sim
