#include "magvis/sim/survey_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/scenario.hpp"
#include "magvis/sim/sensors.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

// Seed streams of the random terms (with the survey's seed).
constexpr std::uint64_t kNoiseStream = 0x5301, kTemporalStream = 0x5302, kOffsetStream = 0x5303;

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

// cos and sin of an angle in degrees, exact at multiples of 90°.
void cosSinDeg(double deg, double& cs, double& sn) {
  const double q = deg / 90.0;
  if (q == std::round(q)) {
    const long k = ((static_cast<long>(std::round(q)) % 4) + 4) % 4;
    const double C[4] = {1.0, 0.0, -1.0, 0.0}, S[4] = {0.0, 1.0, 0.0, -1.0};
    cs = C[k];
    sn = S[k];
    return;
  }
  cs = std::cos(deg * c::kDegToRad);
  sn = std::sin(deg * c::kDegToRad);
}

// A line p(s) = offset·w + s·dir (north, east), s along dir, clipped to the area.
struct LinePlan {
  double offset = 0.0, s0 = 0.0, s1 = 0.0;
  std::size_t count = 0;
};

// The s range of the line offset·w + s·dir inside [0, N] × [0, E]; false if none.
bool clip(double offset, const double w[2], const double dir[2], double N, double E, double& s0, double& s1) {
  const double lim[2] = {N, E};
  s0 = -1e300;
  s1 = 1e300;
  for (int a = 0; a < 2; ++a) {
    const double p0 = offset * w[a];
    if (dir[a] == 0.0) {
      if (p0 < -1e-9 || p0 > lim[a] + 1e-9) return false;
      continue;
    }
    double lo = (0.0 - p0) / dir[a], hi = (lim[a] - p0) / dir[a];
    if (lo > hi) std::swap(lo, hi);
    s0 = std::max(s0, lo);
    s1 = std::min(s1, hi);
  }
  return s1 >= s0;
}

// The lines of one kind: offsets along w from the least projection of the
// area's corners, spacing apart; each with at least two samples ds apart.
Result<std::vector<LinePlan>> planLines(const double w[2], const double dir[2], double spacing, double ds, double N,
                                        double E, double max_samples, const char* kind) {
  double lo = 1e300, hi = -1e300;
  for (double n : {0.0, N})
    for (double e : {0.0, E}) {
      const double p = n * w[0] + e * w[1];
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
  const double lines = std::floor((hi - lo) / spacing + 1e-9) + 1.0;
  if (lines > max_samples) {
    return Error{std::string("simulateSurvey: ") + num(lines) + " " + kind +
                 " exceed max_samples = " + num(max_samples)};
  }
  std::vector<LinePlan> out;
  for (int k = 0; k < static_cast<int>(lines); ++k) {
    LinePlan p;
    p.offset = lo + k * spacing;
    if (!clip(p.offset, w, dir, N, E, p.s0, p.s1)) continue;
    const double steps = std::floor((p.s1 - p.s0) / ds + 1e-9);
    if (steps < 1.0) continue;  // shorter than one sample step
    if (steps + 1.0 > max_samples) {
      return Error{std::string("simulateSurvey: a line of ") + num(steps + 1.0) +
                   " samples exceeds max_samples = " + num(max_samples)};
    }
    p.count = static_cast<std::size_t>(steps) + 1;
    out.push_back(p);
  }
  return out;
}

Result<void> checkOptions(const SurveyOptions& o) {
  auto bad = [](const std::string& what) { return Result<void>(Error{"simulateSurvey: " + what}); };
  auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
  auto nonNegative = [](double x) { return x >= 0.0 && std::isfinite(x); };
  if (!(std::abs(o.lat0_deg) < 89.0)) return bad("lat0_deg must be within ±89 deg, is " + num(o.lat0_deg));
  if (!std::isfinite(o.lon0_deg)) return bad("lon0_deg must be finite, is " + num(o.lon0_deg));
  if (!positive(o.extent_north_m)) return bad("extent_north_m must be positive, is " + num(o.extent_north_m));
  if (!positive(o.extent_east_m)) return bad("extent_east_m must be positive, is " + num(o.extent_east_m));
  if (!std::isfinite(o.alt_m)) return bad("alt_m must be finite, is " + num(o.alt_m));
  if (!positive(o.line_spacing_m)) return bad("line_spacing_m must be positive, is " + num(o.line_spacing_m));
  if (!std::isfinite(o.line_heading_deg)) return bad("line_heading_deg must be finite, is " + num(o.line_heading_deg));
  if (!positive(o.tie_spacing_m) || o.tie_spacing_m < o.line_spacing_m) {
    return bad("tie_spacing_m " + num(o.tie_spacing_m) + " m must be finite and ≥ line_spacing_m " +
               num(o.line_spacing_m) + " m");
  }
  if (!positive(o.speed_m_s)) return bad("speed_m_s must be positive, is " + num(o.speed_m_s));
  if (!positive(o.rate_Hz)) return bad("rate_Hz must be positive, is " + num(o.rate_Hz));
  if (!nonNegative(o.turn_s)) return bad("turn_s must be ≥ 0, is " + num(o.turn_s));
  if (!nonNegative(o.noise_nT)) return bad("noise_nT must be ≥ 0, is " + num(o.noise_nT));
  if (!std::isfinite(o.heading_error_nT)) return bad("heading_error_nT must be finite, is " + num(o.heading_error_nT));
  if (!nonNegative(o.temporal_residual_nT)) {
    return bad("temporal_residual_nT must be ≥ 0, is " + num(o.temporal_residual_nT));
  }
  if (o.temporal_residual_nT > 0.0 && !positive(o.temporal_residual_tau_s)) {
    return bad("temporal_residual_tau_s must be positive, is " + num(o.temporal_residual_tau_s));
  }
  if (!nonNegative(o.line_offset_nT)) return bad("line_offset_nT must be ≥ 0, is " + num(o.line_offset_nT));
  if (!positive(o.max_samples)) return bad("max_samples must be positive, is " + num(o.max_samples));
  return {};
}

}  // namespace

Result<SimulatedSurvey> simulateSurvey(const AnomalyField& field, const SurveyOptions& o, std::uint64_t seed) {
  if (auto ok = checkOptions(o); !ok) return ok.error();
  if (!field) return Error{"simulateSurvey: no field given"};
  const double N = o.extent_north_m, E = o.extent_east_m, ds = o.speed_m_s / o.rate_Hz;

  // Directions (north, east): u along the survey lines, v = u turned +90°.
  double cu = 1.0, su = 0.0;
  cosSinDeg(o.line_heading_deg, cu, su);
  const double u[2] = {cu, su}, v[2] = {-su, cu};
  auto lines = planLines(v, u, o.line_spacing_m, ds, N, E, o.max_samples, "survey lines");
  if (!lines) return lines.error();
  auto ties = planLines(u, v, o.tie_spacing_m, ds, N, E, o.max_samples, "tie lines");
  if (!ties) return ties.error();
  if (lines->empty()) {
    return Error{"simulateSurvey: no survey line of two samples fits the area (" + num(N) + " × " + num(E) +
                 " m, sample step " + num(ds) + " m)"};
  }
  double total = 0.0;
  for (const auto* set : {&*lines, &*ties})
    for (const LinePlan& p : *set) total += static_cast<double>(p.count);
  if (total > o.max_samples) {
    return Error{"simulateSurvey: " + num(total) + " samples (" + std::to_string(lines->size()) + " lines, " +
                 std::to_string(ties->size()) + " ties) exceed max_samples = " + num(o.max_samples) +
                 ": widen line_spacing_m, shrink the area or lower rate_Hz"};
  }

  // Frame: synthesizeMap's grid at alt_m.
  const double lat0 = o.lat0_deg * c::kDegToRad, lon0 = o.lon0_deg * c::kDegToRad;
  const double lat_c = lat0 + 0.5 * N / geo::metresPerRadianLat(lat0, o.alt_m);
  const double m_lat = geo::metresPerRadianLat(lat_c, o.alt_m), m_lon = geo::metresPerRadianLon(lat_c, o.alt_m);

  SimulatedSurvey r;
  const std::size_t n = static_cast<std::size_t>(total);
  for (auto* vec :
       {&r.data.lat_rad, &r.data.lon_rad, &r.data.alt_m, &r.data.value_nT, &r.data.line, &r.data.t_s, &r.north_m,
        &r.east_m, &r.truth_nT, &r.noise_nT, &r.heading_nT, &r.temporal_nT, &r.line_offset_nT}) {
    vec->reserve(n);
  }
  std::mt19937_64 noise_rng(streamSeed(seed, kNoiseStream)), offset_rng(streamSeed(seed, kOffsetStream));
  std::normal_distribution<double> n01;
  Fogm temporal(o.temporal_residual_nT, o.temporal_residual_tau_s > 0.0 ? o.temporal_residual_tau_s : 1.0,
                streamSeed(seed, kTemporalStream));
  double t_line = 0.0, t_prev = 0.0;
  bool first_sample = true;
  r.survey_lines = static_cast<int>(lines->size());
  r.tie_lines = static_cast<int>(ties->size());
  for (int kind = 0; kind < 2; ++kind) {
    const std::vector<LinePlan>& set = kind == 0 ? *lines : *ties;
    const double* w = kind == 0 ? v : u;    // across
    const double* dir = kind == 0 ? u : v;  // along
    for (std::size_t k = 0; k < set.size(); ++k) {
      const LinePlan& p = set[k];
      SurveyLine L;
      L.number = (kind == 0 ? 1001.0 : 2001.0) + static_cast<double>(k);
      L.tie = kind == 1;
      L.offset_m = p.offset;
      L.direction = k % 2 == 0 ? 1 : -1;
      const double track = o.line_heading_deg + (kind == 1 ? 90.0 : 0.0) + (L.direction < 0 ? 180.0 : 0.0);
      L.track_deg = std::fmod(std::fmod(track, 360.0) + 360.0, 360.0);
      L.first = r.data.size();
      L.count = p.count;
      L.level_offset_nT = o.line_offset_nT > 0.0 ? o.line_offset_nT * n01(offset_rng) : 0.0;
      // heading_error · cos(track − line_heading): ±1 on survey lines, 0 on ties.
      const double heading = kind == 0 ? o.heading_error_nT * L.direction : 0.0;
      for (std::size_t q = 0; q < p.count; ++q) {
        const double s = L.direction > 0 ? p.s0 + static_cast<double>(q) * ds : p.s1 - static_cast<double>(q) * ds;
        const double north = std::clamp(p.offset * w[0] + s * dir[0], 0.0, N);
        const double east = std::clamp(p.offset * w[1] + s * dir[1], 0.0, E);
        const double lat = lat0 + north / m_lat, lon = lon0 + east / m_lon;
        const double t = t_line + static_cast<double>(q) / o.rate_Hz;
        const double truth = field(lat, lon, o.alt_m);
        if (!std::isfinite(truth)) {
          return Error{"simulateSurvey: the field is " + num(truth) + " at line " + num(L.number) + " sample " +
                       std::to_string(q) + " (north " + num(north) + " m, east " + num(east) + " m, alt " +
                       num(o.alt_m) + " m)"};
        }
        const double noise = o.noise_nT > 0.0 ? o.noise_nT * n01(noise_rng) : 0.0;
        double tv = 0.0;
        if (o.temporal_residual_nT > 0.0) tv = first_sample ? temporal.value() : temporal.step(t - t_prev);
        first_sample = false;
        t_prev = t;
        r.data.lat_rad.push_back(lat);
        r.data.lon_rad.push_back(lon);
        r.data.alt_m.push_back(o.alt_m);
        r.data.value_nT.push_back(truth + noise + heading + tv + L.level_offset_nT);
        r.data.line.push_back(L.number);
        r.data.t_s.push_back(t);
        r.north_m.push_back(north);
        r.east_m.push_back(east);
        r.truth_nT.push_back(truth);
        r.noise_nT.push_back(noise);
        r.heading_nT.push_back(heading);
        r.temporal_nT.push_back(tv);
        r.line_offset_nT.push_back(L.level_offset_nT);
      }
      t_line = t_prev + o.turn_s;
      r.lines.push_back(L);
    }
  }
  return r;
}

}  // namespace magvis::sim
