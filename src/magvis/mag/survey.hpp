#pragma once
// Aeromagnetic survey data: the samples of a survey flown on lines (the
// input of the map maker, mag/gridding.hpp, and the output of the survey
// simulator, sim/survey_sim.hpp). One sample per index, all vectors of one
// length; samples of a line are consecutive and in flight order.
#include <cstdint>
#include <vector>

namespace magvis::mag {

struct SurveyData {
  std::vector<double> lat_rad;   ///< [rad]
  std::vector<double> lon_rad;   ///< [rad]
  std::vector<double> alt_m;     ///< height above the ellipsoid [m]
  std::vector<double> value_nT;  ///< the anomaly field measured (main field and diurnal removed) [nT]
  std::vector<double> line;      ///< line number as the survey writes it (1003.01, ...)
  std::vector<double> t_s;       ///< time of the sample [s] (optional: empty when unknown)
  std::size_t size() const { return value_nT.size(); }
};

}  // namespace magvis::mag
