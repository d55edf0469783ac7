#include "magvis/sim/magnetic_world.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/flight_plan.hpp"
#include "magvis/sim/survey_sim.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

constexpr std::uint64_t kStreamSurvey = 9;  // beside flight_simulator.cpp's streams 1..8

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

Result<MagneticWorld> buildMagneticWorld(const Scenario& s) {
  const MapOptions& mo = s.map;
  const mag::SyntheticMapOptions& syn = mo.synthetic;
  if (mo.truth_spacing_m == 0.0) {
    if (mo.survey.enabled)
      return Error{"map.survey.enabled: a survey needs a truth finer than the map (map.truth_spacing_m > 0)"};
    auto m = mag::synthesizeMap(syn);
    if (!m) return Error{"map: " + m.error().message};
    return MagneticWorld{std::move(*m), nullptr, "synthetic (seed " + std::to_string(syn.seed) + ")", std::nullopt};
  }
  if (!(mo.truth_spacing_m > 0.0) || !(mo.truth_spacing_m <= syn.spacing_m))
    return Error{"map.truth_spacing_m = " + fmt(mo.truth_spacing_m) +
                 ": must be > 0 and at most map.synthetic.spacing_m (" + fmt(syn.spacing_m) + " m)"};

  // The altitudes the truth must answer: the flight's and the survey's.
  auto route = planRoute(s.trajectory);
  if (!route) return route.error();
  double lo = s.trajectory.start_alt_m, hi = lo;
  for (const auto& leg : route->legs) {
    lo = std::min(lo, leg.alt_m);
    hi = std::max(hi, leg.alt_m);
  }
  lo = std::min({lo, syn.alt_m, mo.survey.enabled ? mo.survey.alt_m : lo});
  hi = std::max(hi, mo.survey.enabled ? mo.survey.alt_m : hi);
  CrustalTruthOptions to;
  to.base = syn;
  to.spacing_m = mo.truth_spacing_m;
  to.alt_min_m = lo;
  to.alt_max_m = hi + 200.0;
  auto truth = CrustalTruth::create(to);
  if (!truth) return Error{"map.truth_spacing_m: " + truth.error().message};
  auto shared = std::make_shared<const CrustalTruth>(std::move(*truth));

  if (!mo.survey.enabled) {
    // The map: the truth sampled on map.synthetic's grid at its altitude.
    mag::MapGrid g;
    g.lat0_rad = syn.lat0_deg * c::kDegToRad;
    g.lon0_rad = syn.lon0_deg * c::kDegToRad;
    const double lat_c = g.lat0_rad + 0.5 * syn.extent_north_m / geo::metresPerRadianLat(g.lat0_rad, syn.alt_m);
    g.dlat_rad = syn.spacing_m / geo::metresPerRadianLat(lat_c, syn.alt_m);
    g.dlon_rad = syn.spacing_m / geo::metresPerRadianLon(lat_c, syn.alt_m);
    g.ny = static_cast<int>(std::floor(syn.extent_north_m / syn.spacing_m)) + 1;
    g.nx = static_cast<int>(std::floor(syn.extent_east_m / syn.spacing_m)) + 1;
    g.alt_m = syn.alt_m;
    g.values_nT.resize(static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(g.nx));
    g.mask.assign(g.values_nT.size(), 1);
    for (int i = 0; i < g.ny; ++i)
      for (int j = 0; j < g.nx; ++j) {
        const double v = shared->at(g.lat0_rad + i * g.dlat_rad, g.lon0_rad + j * g.dlon_rad, g.alt_m);
        const std::size_t q = static_cast<std::size_t>(i) * static_cast<std::size_t>(g.nx) +
                              static_cast<std::size_t>(j);
        g.values_nT[q] = std::isfinite(v) ? v : 0.0;
        g.mask[q] = std::isfinite(v) ? 1 : 0;
      }
    g.info = "the crustal truth sampled every " + fmt(syn.spacing_m) + " m";
    auto m = mag::Map::create(std::move(g), "map.synthetic");
    if (!m) return m.error();
    return MagneticWorld{std::move(*m), shared,
                         "the " + fmt(mo.truth_spacing_m) + " m crustal truth (seed " + std::to_string(syn.seed) +
                             ") sampled every " + fmt(syn.spacing_m) + " m",
                         std::nullopt};
  }

  const SurveyMapOptions& so = mo.survey;
  SurveyOptions o;
  const double lat0 = syn.lat0_deg * c::kDegToRad;
  o.lat0_deg = (lat0 + so.margin_m / geo::metresPerRadianLat(lat0, syn.alt_m)) * c::kRadToDeg;
  o.lon0_deg = syn.lon0_deg + so.margin_m / geo::metresPerRadianLon(lat0, syn.alt_m) * c::kRadToDeg;
  o.extent_north_m = syn.extent_north_m - 2.0 * so.margin_m;
  // A whole number of line spacings across, so that the outermost lines lie
  // on the edges of the gridded area: the map maker masks what lies beyond
  // them, and the continuation to the flight levels needs every cell.
  o.extent_east_m = std::floor((syn.extent_east_m - 2.0 * so.margin_m) / so.line_spacing_m) * so.line_spacing_m;
  if (!(o.extent_north_m > so.line_spacing_m) || !(o.extent_east_m > so.line_spacing_m))
    return Error{"map.survey.margin_m = " + fmt(so.margin_m) + ": leaves no room for lines " + fmt(so.line_spacing_m) +
                 " m apart in the map's " + fmt(syn.extent_north_m) + " x " + fmt(syn.extent_east_m) + " m"};
  o.alt_m = so.alt_m;
  o.line_spacing_m = so.line_spacing_m;
  o.tie_spacing_m = so.tie_spacing_m;
  o.speed_m_s = so.speed_m_s;
  o.rate_Hz = so.rate_Hz;
  o.noise_nT = so.noise_nT;
  o.heading_error_nT = so.heading_error_nT;
  o.temporal_residual_nT = so.temporal_residual_nT;
  o.temporal_residual_tau_s = so.temporal_residual_tau_s;
  o.line_offset_nT = so.line_offset_nT;
  const CrustalTruth* tp = shared.get();
  auto sv = simulateSurvey([tp](double lat, double lon, double alt) { return tp->at(lat, lon, alt); }, o,
                           streamSeed(s.seed, kStreamSurvey));
  if (!sv) return Error{"map.survey: " + sv.error().message};
  mag::GridOptions go;
  go.cell_m = so.cell_m;
  auto g = mag::gridSurvey(std::move(sv->data), go);
  if (!g) return Error{"map.survey: " + g.error().message};
  if (g->report.cells_masked > 0)
    return Error{"map.survey: the gridded map masks " + std::to_string(g->report.cells_masked) +
                 " cells (far from the lines or beyond the outermost ones); the simulator continues the map to the "
                 "flight levels and needs every cell: closer lines (line_spacing_m, tie_spacing_m)"};
  std::string src = "a survey of the " + fmt(mo.truth_spacing_m) + " m crustal truth (seed " +
                    std::to_string(syn.seed) + "): lines " + fmt(so.line_spacing_m) + " m, ties " +
                    fmt(so.tie_spacing_m) + " m at " + fmt(so.alt_m) + " m, gridded to " + fmt(so.cell_m) + " m";
  return MagneticWorld{std::move(g->map), shared, src, std::move(g->report)};
}

}  // namespace magvis::sim
