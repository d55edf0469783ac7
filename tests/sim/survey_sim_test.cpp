#include "magvis/sim/survey_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/crustal_truth.hpp"

namespace magvis::sim {

namespace {

namespace c = magvis::constants;

const double kLat0 = 39.0 * c::kDegToRad, kLon0 = -95.5 * c::kDegToRad;

// Linear in latitude and longitude, so linear along every straight line of
// the survey (about 0.05 nT/m north, 0.03 nT/m east).
double planar(double lat, double lon, double) { return 3.2e5 * (lat - kLat0) + 1.5e5 * (lon - kLon0) + 40.0; }

// A field with structure on the scale of the line spacing.
double wavy(double lat, double lon, double alt) {
  return 80.0 * std::sin((lat - kLat0) * 6.371e6 / 700.0) * std::cos((lon - kLon0) * 4.95e6 / 1100.0) - 0.01 * alt;
}

SurveyOptions errorFree() {
  SurveyOptions o;
  o.noise_nT = o.heading_error_nT = o.temporal_residual_nT = o.line_offset_nT = 0.0;
  return o;
}

// The values y of line L linearly interpolated to position `pos` along
// north (along_north) or east.
double along(const SimulatedSurvey& s, const SurveyLine& L, const std::vector<double>& y, bool along_north,
             double pos) {
  const std::vector<double>& x = along_north ? s.north_m : s.east_m;
  for (std::size_t k = L.first; k + 1 < L.first + L.count; ++k) {
    const double a = x[k], b = x[k + 1];
    if ((pos - a) * (pos - b) <= 0.0 && a != b) {
      const double w = (pos - a) / (b - a);
      return y[k] + w * (y[k + 1] - y[k]);
    }
  }
  return std::nan("");
}

}  // namespace

// GIVEN a 2000 m (north) × 1200 m (east) area, lines 400 m apart north-south,
//       ties 800 m apart, 70 m/s at 10 Hz
// THEN 4 lines at east 0, 400, 800, 1200 m (1001…1004) and 3 ties at north 0,
//      800, 1600 m (2001…2003), 286 samples 7 m apart each, alternating
//      directions, time 0.1 s a sample and 90 s a turn, ties after the lines.
TEST(SurveySim, SmallAreaGeometry) {
  SurveyOptions o = errorFree();
  o.extent_north_m = 2000.0;
  o.extent_east_m = 1200.0;
  o.tie_spacing_m = 800.0;
  const auto r = simulateSurvey(planar, o, 1);
  ASSERT_TRUE(r) << r.error().message;
  const SimulatedSurvey& s = *r;
  ASSERT_EQ(s.survey_lines, 4);
  ASSERT_EQ(s.tie_lines, 3);
  ASSERT_EQ(s.lines.size(), 7u);
  EXPECT_EQ(s.data.size(), 4u * 286u + 3u * 172u);
  const double lat_c = kLat0 + 0.5 * 2000.0 / geo::metresPerRadianLat(kLat0, 300.0);
  const double m_lat = geo::metresPerRadianLat(lat_c, 300.0), m_lon = geo::metresPerRadianLon(lat_c, 300.0);
  double t_end = -1.0;
  for (std::size_t l = 0; l < s.lines.size(); ++l) {
    const SurveyLine& L = s.lines[l];
    const int k = static_cast<int>(l < 4 ? l : l - 4);
    EXPECT_EQ(L.number, (L.tie ? 2001.0 : 1001.0) + k);
    EXPECT_EQ(L.tie, l >= 4);
    EXPECT_EQ(L.direction, k % 2 == 0 ? 1 : -1);
    EXPECT_EQ(L.count, L.tie ? 172u : 286u);  // floor(1200/7)+1, floor(2000/7)+1
    if (l > 0) {
      EXPECT_NEAR(s.data.t_s[L.first] - t_end, 90.0, 1e-9);
    }
    for (std::size_t q = 0; q < L.count; ++q) {
      const std::size_t i = L.first + q;
      EXPECT_EQ(s.data.line[i], L.number);
      EXPECT_EQ(s.data.alt_m[i], 300.0);
      const double across = L.tie ? s.north_m[i] : s.east_m[i], pos = L.tie ? s.east_m[i] : s.north_m[i];
      EXPECT_NEAR(across, (L.tie ? 800.0 : 400.0) * k, 1e-9);
      const double start = L.direction > 0 ? 0.0 : (L.tie ? 1200.0 : 2000.0);
      EXPECT_NEAR(pos, start + L.direction * 7.0 * static_cast<double>(q), 1e-9);
      if (q > 0) {
        EXPECT_NEAR(s.data.t_s[i] - s.data.t_s[i - 1], 0.1, 1e-9);
      }
      EXPECT_NEAR(s.data.lat_rad[i], kLat0 + s.north_m[i] / m_lat, 1e-13);
      EXPECT_NEAR(s.data.lon_rad[i], kLon0 + s.east_m[i] / m_lon, 1e-13);
    }
    t_end = s.data.t_s[L.first + L.count - 1];
  }
  EXPECT_EQ(s.data.t_s.front(), 0.0);
  // 4 lines of 28.5 s + 3 ties of 17.1 s + 6 turns.
  EXPECT_NEAR(s.data.t_s.back(), 4 * 28.5 + 3 * 17.1 + 6 * 90.0, 1e-9);
}

// GIVEN the default survey (30 km, every error on) over a wavy field
// THEN each sample's truth is the field at its position, its value the
//      truth plus the terms (exactly); with every error off, the value is the
//      field.
TEST(SurveySim, ValueIsTheFieldPlusItsTerms) {
  const auto r = simulateSurvey(wavy, {}, 11);
  ASSERT_TRUE(r) << r.error().message;
  const SimulatedSurvey& s = *r;
  EXPECT_EQ(s.survey_lines, 76);
  EXPECT_EQ(s.tie_lines, 8);
  std::printf("default survey: %zu samples, %d lines, %d ties, %.2f h\n", s.data.size(), s.survey_lines, s.tie_lines,
              s.data.t_s.back() / 3600.0);
  std::size_t bad_truth = 0, bad_sum = 0;
  double noise2 = 0.0;
  for (std::size_t i = 0; i < s.data.size(); ++i) {
    bad_truth += s.truth_nT[i] != wavy(s.data.lat_rad[i], s.data.lon_rad[i], s.data.alt_m[i]);
    bad_sum += s.data.value_nT[i] !=
               s.truth_nT[i] + s.noise_nT[i] + s.heading_nT[i] + s.temporal_nT[i] + s.line_offset_nT[i];
    noise2 += s.noise_nT[i] * s.noise_nT[i];
  }
  EXPECT_EQ(bad_truth, 0u);
  EXPECT_EQ(bad_sum, 0u);
  EXPECT_NEAR(std::sqrt(noise2 / static_cast<double>(s.data.size())), 0.1, 0.001);
  for (const SurveyLine& L : s.lines)
    for (std::size_t q = 0; q < L.count; ++q) ASSERT_EQ(s.line_offset_nT[L.first + q], L.level_offset_nT);

  const auto z = simulateSurvey(wavy, errorFree(), 11);
  ASSERT_TRUE(z);
  ASSERT_EQ(z->data.size(), s.data.size());
  std::size_t differs = 0;
  for (std::size_t i = 0; i < z->data.size(); ++i)
    differs += z->data.value_nT[i] != wavy(z->data.lat_rad[i], z->data.lon_rad[i], z->data.alt_m[i]);
  EXPECT_EQ(differs, 0u);
}

// GIVEN heading error alone (1.5 nT)
// THEN +1.5 nT on survey lines flown along the line heading, −1.5 nT on the
//      reversed ones, 0 on the ties (track ⟂ line heading), for north-south
//      and east-west lines.
TEST(SurveySim, HeadingErrorSign) {
  for (const double heading : {0.0, 90.0}) {
    SurveyOptions o = errorFree();
    o.extent_north_m = o.extent_east_m = 5000.0;
    o.heading_error_nT = 1.5;
    o.line_heading_deg = heading;
    const auto r = simulateSurvey(planar, o, 3);
    ASSERT_TRUE(r);
    for (const SurveyLine& L : r->lines) {
      const std::size_t a = L.first, b = L.first + L.count - 1;
      // The direction flown: north for heading 0, east for 90 (lines), east / south for ties.
      const std::vector<double>& x = (heading == 0.0) != L.tie ? r->north_m : r->east_m;
      const double sign = (heading == 90.0 && L.tie) ? -1.0 : 1.0;  // ties of E-W lines fly +v = south
      EXPECT_EQ(x[b] > x[a], sign * L.direction > 0) << L.number;
      const double expected = L.tie ? 0.0 : 1.5 * L.direction;
      for (std::size_t i = a; i <= b; ++i) {
        ASSERT_EQ(r->heading_nT[i], expected) << L.number;
        ASSERT_NEAR(r->data.value_nT[i] - r->truth_nT[i], expected, 1e-12) << L.number;
      }
      EXPECT_NEAR(L.track_deg, std::fmod(heading + (L.tie ? 90.0 : 0.0) + (L.direction < 0 ? 180.0 : 0.0), 360.0),
                  1e-12);
    }
  }
}

// GIVEN the default survey over 29.4 km × 29.4 km and a planar field (linear
//       along every line), no white noise
// WHEN each of the 74 × 8 line/tie crossings is interpolated on both
// THEN the misfit line − tie is the line offsets' difference plus the line's
//      heading error plus the temporal residuals' difference (to 1e-9 nT);
//      without the temporal residual, the offsets and heading alone.
TEST(SurveySim, CrossingMisfitsAreTheErrorTerms) {
  for (const bool temporal : {false, true}) {
    SurveyOptions o;
    o.extent_north_m = o.extent_east_m = 29400.0;  // 4200 sample steps: every line ends on the edges
    o.noise_nT = 0.0;
    if (!temporal) o.temporal_residual_nT = 0.0;
    const auto r = simulateSurvey(planar, o, 5);
    ASSERT_TRUE(r);
    const SimulatedSurvey& s = *r;
    int crossings = 0;
    double worst = 0.0, m2 = 0.0, t2 = 0.0;
    for (const SurveyLine& L : s.lines) {
      if (L.tie) continue;
      for (const SurveyLine& T : s.lines) {
        if (!T.tie) continue;
        const double e = L.offset_m, n = T.offset_m;  // the crossing (north n, east e)
        const double misfit = along(s, L, s.data.value_nT, true, n) - along(s, T, s.data.value_nT, false, e);
        const double dt = along(s, L, s.temporal_nT, true, n) - along(s, T, s.temporal_nT, false, e);
        const double expected = (L.level_offset_nT - T.level_offset_nT) + s.heading_nT[L.first] + dt;
        ASSERT_TRUE(std::isfinite(misfit)) << L.number << " × " << T.number;
        worst = std::max(worst, std::abs(misfit - expected));
        m2 += misfit * misfit;
        t2 += dt * dt;
        ++crossings;
      }
    }
    std::printf("temporal %s: %d crossings, misfit RMS %.2f nT (temporal part %.2f nT), |misfit − terms| ≤ %.1e nT\n",
                temporal ? "on" : "off", crossings, std::sqrt(m2 / crossings), std::sqrt(t2 / crossings), worst);
    EXPECT_EQ(crossings, 74 * 8);
    EXPECT_LT(worst, 1e-9);
    EXPECT_GT(std::sqrt(m2 / crossings), 2.0);  // the errors show at the crossings
    if (temporal) {
      EXPECT_GT(std::sqrt(t2 / crossings), 0.3);
    } else {
      EXPECT_EQ(t2, 0.0);
    }
  }
}

// GIVEN the default survey with the temporal residual alone
// THEN it is a first-order Gauss-Markov process in the samples' time: the
//      innovations x_k − e^{−Δt/τ} x_{k−1}, over σ √(1 − e^{−2Δt/τ}), have
//      unit standard deviation (1.5 %) and zero mean, across the turns too;
//      and the line offsets have σ 3 nT (within 25 %, 84 lines).
TEST(SurveySim, TemporalResidualAndOffsetStatistics) {
  SurveyOptions o = errorFree();
  o.temporal_residual_nT = 1.0;
  o.line_offset_nT = 3.0;
  const auto r = simulateSurvey(planar, o, 9);
  ASSERT_TRUE(r);
  const SimulatedSurvey& s = *r;
  double sum = 0.0, s2 = 0.0;
  const std::size_t n = s.data.size();
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = s.data.t_s[k] - s.data.t_s[k - 1], a = std::exp(-dt / 1800.0);
    const double w = (s.temporal_nT[k] - a * s.temporal_nT[k - 1]) / std::sqrt(1.0 - a * a);
    sum += w;
    s2 += w * w;
  }
  const double mean = sum / static_cast<double>(n - 1), sd = std::sqrt(s2 / static_cast<double>(n - 1) - mean * mean);
  double o2 = 0.0;
  for (const SurveyLine& L : s.lines) o2 += L.level_offset_nT * L.level_offset_nT;
  const double offset_sd = std::sqrt(o2 / static_cast<double>(s.lines.size()));
  std::printf("temporal innovations: mean %.4f, sd %.4f (σ units); line offsets RMS %.2f nT over %zu lines\n", mean, sd,
              offset_sd, s.lines.size());
  EXPECT_NEAR(sd, 1.0, 0.015);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(offset_sd, 3.0, 0.75);
}

// GIVEN one seed twice, another seed, and the first seed without heading error
// THEN the same seed repeats every value; another seed changes every random
//      term but no position or time; switching one term off leaves the others.
TEST(SurveySim, SeedsAndStreams) {
  SurveyOptions o;
  o.extent_north_m = o.extent_east_m = 6000.0;
  const auto a = simulateSurvey(wavy, o, 1), b = simulateSurvey(wavy, o, 1), c = simulateSurvey(wavy, o, 2);
  o.heading_error_nT = 0.0;
  const auto d = simulateSurvey(wavy, o, 1);
  ASSERT_TRUE(a && b && c && d);
  EXPECT_EQ(a->data.value_nT, b->data.value_nT);
  EXPECT_EQ(a->data.lat_rad, c->data.lat_rad);
  EXPECT_EQ(a->data.t_s, c->data.t_s);
  EXPECT_NE(a->noise_nT, c->noise_nT);
  EXPECT_NE(a->temporal_nT, c->temporal_nT);
  EXPECT_NE(a->line_offset_nT, c->line_offset_nT);
  EXPECT_NE(a->data.value_nT, c->data.value_nT);
  EXPECT_EQ(a->noise_nT, d->noise_nT);
  EXPECT_EQ(a->temporal_nT, d->temporal_nT);
  EXPECT_EQ(a->line_offset_nT, d->line_offset_nT);
  EXPECT_NE(a->heading_nT, d->heading_nT);
}

// GIVEN lines at 30° over a 5 km × 4 km area
// THEN every sample is inside the area, each line's samples are 7 m apart
//      along ±u at one offset across, consecutive lines 400 m apart, ties
//      perpendicular and 2000 m apart (the one through the corner dropped).
TEST(SurveySim, RotatedLines) {
  SurveyOptions o = errorFree();
  o.extent_north_m = 5000.0;
  o.extent_east_m = 4000.0;
  o.line_heading_deg = 30.0;
  o.tie_spacing_m = 2000.0;
  const auto r = simulateSurvey(planar, o, 1);
  ASSERT_TRUE(r) << r.error().message;
  const SimulatedSurvey& s = *r;
  const double cu = std::cos(30.0 * c::kDegToRad), su = std::sin(30.0 * c::kDegToRad);
  std::printf("30° lines over 5 × 4 km: %d lines, %d ties, %zu samples\n", s.survey_lines, s.tie_lines, s.data.size());
  EXPECT_GE(s.survey_lines, 14);  // the area's width across the lines is 4000 cos30 + 5000 sin30 = 5964 m
  EXPECT_LE(s.survey_lines, 15);
  EXPECT_EQ(s.tie_lines, 3);  // at 2000, 4000, 6000 m of the 6330 m along u
  for (std::size_t i = 0; i < s.data.size(); ++i) {
    ASSERT_GE(s.north_m[i], 0.0);
    ASSERT_LE(s.north_m[i], 5000.0);
    ASSERT_GE(s.east_m[i], 0.0);
    ASSERT_LE(s.east_m[i], 4000.0);
  }
  double prev_line = std::nan(""), prev_tie = std::nan("");
  for (const SurveyLine& L : s.lines) {
    // Across (w) and along (a) unit vectors of this kind of line.
    const double wn = L.tie ? cu : -su, we = L.tie ? su : cu, an = L.tie ? -su : cu, ae = L.tie ? cu : su;
    for (std::size_t i = L.first; i < L.first + L.count; ++i) {
      EXPECT_NEAR(s.north_m[i] * wn + s.east_m[i] * we, L.offset_m, 1e-6);
      if (i > L.first) {
        const double step = (s.north_m[i] - s.north_m[i - 1]) * an + (s.east_m[i] - s.east_m[i - 1]) * ae;
        EXPECT_NEAR(step, 7.0 * L.direction, 1e-6);
      }
    }
    double& prev = L.tie ? prev_tie : prev_line;
    if (!std::isnan(prev)) {
      EXPECT_NEAR(L.offset_m - prev, L.tie ? 2000.0 : 400.0, 1e-9);
    }
    prev = L.offset_m;
  }
}

TEST(SurveySim, RejectsBadOptions) {
  auto message = [](const SurveyOptions& o, const AnomalyField& f = planar) {
    const auto r = simulateSurvey(f, o, 1);
    return r ? std::string() : r.error().message;
  };
  SurveyOptions o;
  o.line_spacing_m = 0.0;
  EXPECT_NE(message(o).find("line_spacing_m"), std::string::npos);
  o = {};
  o.tie_spacing_m = 100.0;
  EXPECT_NE(message(o).find("tie_spacing_m 100"), std::string::npos);
  o = {};
  o.speed_m_s = -70.0;
  EXPECT_NE(message(o).find("speed_m_s"), std::string::npos);
  o = {};
  o.temporal_residual_tau_s = 0.0;
  EXPECT_NE(message(o).find("temporal_residual_tau_s"), std::string::npos);
  o.temporal_residual_nT = 0.0;  // no residual: τ is not used
  EXPECT_EQ(message(o), "");
  o = {};
  o.noise_nT = -0.1;
  EXPECT_NE(message(o).find("noise_nT"), std::string::npos);
  o = {};
  o.extent_north_m = o.extent_east_m = 1e6;
  const std::string big = message(o);
  EXPECT_NE(big.find("max_samples"), std::string::npos) << big;
  std::printf("%s\n", big.c_str());
  o = {};
  const std::string off = message(o,
                                  [](double lat, double, double) { return lat > kLat0 + 1e-3 ? std::nan("") : 1.0; });
  EXPECT_NE(off.find("line 1001"), std::string::npos) << off;
}

// GIVEN a 6 km crustal truth and a survey over the same area at its base altitude
// THEN the survey records the truth at its samples, edges included.
TEST(SurveySim, FliesOverACrustalTruth) {
  CrustalTruthOptions to;
  to.base.extent_north_m = to.base.extent_east_m = 6000.0;
  to.alt_max_m = 600.0;
  const auto truth = CrustalTruth::create(to);
  ASSERT_TRUE(truth) << truth.error().message;
  SurveyOptions o;
  o.extent_north_m = o.extent_east_m = 6000.0;
  const auto r = simulateSurvey([&](double lat, double lon, double alt) { return truth->at(lat, lon, alt); }, o, 1);
  ASSERT_TRUE(r) << r.error().message;
  double s2 = 0.0;
  for (std::size_t i = 0; i < r->data.size(); ++i) {
    ASSERT_EQ(r->truth_nT[i], truth->at(r->data.lat_rad[i], r->data.lon_rad[i], 300.0));
    s2 += r->truth_nT[i] * r->truth_nT[i];
  }
  EXPECT_GT(std::sqrt(s2 / static_cast<double>(r->data.size())), 30.0);
}

}  // namespace magvis::sim
