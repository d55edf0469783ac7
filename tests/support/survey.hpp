#pragma once
// Small aeromagnetic surveys for tests of the map maker: a fine synthetic
// field and straight lines flown over it (north-south lines, east-west ties),
// with a level offset per line and white noise.
#include <cmath>
#include <map>
#include <random>

#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/mag/survey.hpp"
#include "magvis/mag/synthetic_map.hpp"

namespace magvis::test {

/// A square synthetic field of `extent_m` at `spacing_m`, 300 m up, 100 nT RMS.
inline mag::Map surveyTruth(double extent_m, double spacing_m, std::uint64_t seed) {
  mag::SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = extent_m;
  o.spacing_m = spacing_m;
  o.seed = seed;
  o.envelope_scale_m = extent_m / 3.0;
  return mag::synthesizeMap(o).value();
}

struct SurveyPlan {
  double extent_m = 6000.0;       ///< square area from the truth's south-west corner [m]
  double margin_m = 100.0;        ///< lines start this far inside the area [m]
  double line_spacing_m = 400.0;  ///< north-south lines [m]
  double tie_spacing_m = 4000.0;  ///< east-west ties [m]
  double step_m = 7.0;            ///< along-line sample spacing [m]
  double alt_m = 300.0;
  double line_offset_nT = 0.0;  ///< level offset per line, 1σ [nT]
  double noise_nT = 0.0;        ///< white noise 1σ [nT]
};

struct Survey {
  mag::SurveyData data;
  std::map<double, double> offsets;  ///< line number -> its offset [nT]
  std::vector<double> truth_nT;      ///< the field at each sample
};

inline Survey flySurvey(const mag::Map& truth, const SurveyPlan& p, std::uint64_t seed) {
  const mag::MapGrid& g = truth.grid();
  const double mlat = geo::metresPerRadianLat(g.lat0_rad, g.alt_m), mlon = geo::metresPerRadianLon(g.lat0_rad, g.alt_m);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  Survey s;
  auto fly = [&](double line, double n0, double e0, double n1, double e1) {
    const double off = p.line_offset_nT * n01(rng);
    s.offsets[line] = off;
    const double len = std::hypot(n1 - n0, e1 - e0);
    for (double a = 0.0; a <= len; a += p.step_m) {
      const double n = n0 + (n1 - n0) * a / len, e = e0 + (e1 - e0) * a / len;
      const double lat = g.lat0_rad + n / mlat, lon = g.lon0_rad + e / mlon;
      const double t = truth.at(lat, lon).value_nT;
      s.data.lat_rad.push_back(lat);
      s.data.lon_rad.push_back(lon);
      s.data.alt_m.push_back(p.alt_m);
      s.data.line.push_back(line);
      s.data.value_nT.push_back(t + off + p.noise_nT * n01(rng));
      s.truth_nT.push_back(t);
    }
  };
  const double lo = p.margin_m, hi = p.extent_m - p.margin_m;
  int k = 0;
  for (double e = lo; e <= hi + 1e-6; e += p.line_spacing_m, ++k) {
    if (k % 2 == 0)
      fly(1001 + k, lo, e, hi, e);
    else
      fly(1001 + k, hi, e, lo, e);
  }
  k = 0;
  // Ties start half a line spacing in, so that none runs along the lines' ends.
  for (double n = lo + 0.5 * p.line_spacing_m; n <= hi + 1e-6; n += p.tie_spacing_m, ++k) fly(2001 + k, n, lo, n, hi);
  return s;
}

}  // namespace magvis::test
