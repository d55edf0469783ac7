#include "magvis/engine/navigator.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <optional>

#include <cmath>
#include <cstdio>
#include <vector>

#include "magvis/config/scenario_file.hpp"
#include "magvis/ins/nav_error.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/flight_simulator.hpp"

// Counts heap allocations (operator new, and malloc — Eigen's allocator —
// through --wrap=malloc on this executable), to show the navigator makes none
// per sample.
#include "support/alloc_hook_malloc.hpp"
#include "support/map_fixtures.hpp"

namespace magvis::engine {

namespace {

// Runs the navigator on a simulated flight in time order: mag-aided (ideal
// compensation: the simulated aircraft term is removed), baro-aided, with or
// without position fixes; also records the free INS for comparison.
struct NavRun {
  double drms = 0.0, ins_drms = 0.0, final_err = 0.0, nees_pos = 0.0;
  std::size_t n = 0, mag_fused = 0, mag_rejected = 0, fixes_fused = 0;
  std::size_t allocations = 0;  ///< heap allocations inside the navigator's calls
};

class NavSink : public sim::SimulationSink {
 public:
  NavSink(const sim::Scenario& s, const sim::SimulationWorld& w, const ins::NavState& start, bool use_fixes)
      : use_fixes_(use_fixes) {
    NavigatorOptions o;
    o.imu = s.imu.errors;
    o.year = s.year;
    o.mag_noise_nT = 1.0;
    nav_ = std::make_unique<Navigator>(start, o, w.maps, std::make_shared<mag::MainField>(w.main_field));
  }
  void imu(const ImuSample& m) override {
    const std::size_t before = test::g_allocations;
    nav_->imu(m);
    run.allocations += test::g_allocations - before;
  }
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& t) override {
    const std::size_t before = test::g_allocations;
    const auto r = nav_->updateScalarMag(s.t, s.value_nT - t.aircraft_nT);
    run.allocations += test::g_allocations - before;
    (r.accepted ? run.mag_fused : run.mag_rejected)++;
  }
  void baro(const BaroSample& b, double, double) override {
    const std::size_t before = test::g_allocations;
    nav_->updateBaro(b);
    run.allocations += test::g_allocations - before;
  }
  void fix(const PositionFix& f) override {
    if (!use_fixes_) return;
    const std::size_t before = test::g_allocations;
    const bool accepted = nav_->updatePositionFix(f).accepted;
    run.allocations += test::g_allocations - before;
    if (accepted) ++run.fixes_fused;
  }
  void truth(const TruthSample& t, const Vec3&, const ins::NavState& free_ins, std::size_t) override {
    if (t.t.nanoseconds() % 1000000000 != 0) return;  // evaluate at 1 Hz
    ins::NavState tr;
    tr.t = t.t;
    tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
    tr.v_eb_n = t.v_eb_n;
    tr.q_n_b = t.q_n_b;
    const Vec3 e = ins::navError(tr, nav_->state()).dp_n;
    const Vec3 ei = ins::navError(tr, free_ins).dp_n;
    sum2_ += e.head<2>().squaredNorm();
    ins2_ += ei.head<2>().squaredNorm();
    const Mat2 P = nav_->P().block<2, 2>(0, 0);
    nees_ += e.head<2>().dot(P.ldlt().solve(e.head<2>()));
    run.final_err = e.head<2>().norm();
    ++run.n;
    run.drms = std::sqrt(sum2_ / static_cast<double>(run.n));
    run.ins_drms = std::sqrt(ins2_ / static_cast<double>(run.n));
    run.nees_pos = nees_ / static_cast<double>(run.n);
  }
  NavRun run;

 private:
  bool use_fixes_;
  std::unique_ptr<Navigator> nav_;
  double sum2_ = 0.0, ins2_ = 0.0, nees_ = 0.0;
};

NavRun fly(double duration_s, bool fixes, std::uint64_t seed) {
  auto sc = config::readScenario(std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml");
  EXPECT_TRUE(sc.ok());
  sim::Scenario s = *sc;
  s.duration_s = duration_s;
  s.seed = seed;
  s.trajectory.rate_Hz = 100.0;
  s.truth_rate_Hz = 10.0;
  // Start on the survey: 300 m over the map (the first item flies there).
  s.trajectory.items.erase(s.trajectory.items.begin(), s.trajectory.items.begin() + 3);
  s.trajectory.start_lat_deg = 39.02 + 4000.0 / 111000.0;
  s.trajectory.start_lon_deg = -95.47 + 2000.0 / 86000.0;
  s.trajectory.start_heading_deg = 0.0;
  auto map = mag::synthesizeMap(s.map.synthetic);
  auto w = sim::buildWorld(s, *map, mag::MainField::dipoleFallback(), "synthetic");
  EXPECT_TRUE(w.ok()) << (w ? "" : w.error().message);
  sim::FlightSynthesizer probe(w->route, s.trajectory);
  NavSink sink(s, *w, probe.truth(), fixes);
  auto r = sim::simulate(s, *w, sink);
  EXPECT_TRUE(r.ok()) << (r ? "" : r.error().message);
  return sink.run;
}

}  // namespace

// GIVEN 20 minutes of survey lines at 300 m with a navigation-grade IMU
// WHEN the navigator fuses the magnetometer (map matching) and the barometer
// THEN its horizontal DRMS is well below the free INS's, and the position
// NEES is of the order of its 2 degrees of freedom.
TEST(Navigator, MagAidingBoundsTheInertialDrift) {
  const NavRun r = fly(1200.0, false, 3);
  std::printf(
      "mag-aided 1200 s: DRMS %.1f m (free INS %.1f m), final %.1f m, NEES(N,E) %.2f, mag fused %zu rejected %zu\n",
      r.drms, r.ins_drms, r.final_err, r.nees_pos, r.mag_fused, r.mag_rejected);
  EXPECT_LT(r.drms, 0.5 * r.ins_drms);
  EXPECT_LT(r.drms, 60.0);
  EXPECT_GT(r.mag_fused, 11900u);  // of 12001
  EXPECT_LT(r.nees_pos, 6.0);
}

// Every call (IMU sample, magnetometer, barometer, fix) works in fixed-size
// storage: no heap allocation per sample.
TEST(Navigator, AllocatesNothingPerSample) {
  const NavRun r = fly(120.0, true, 5);
  EXPECT_GT(r.mag_fused, 1000u);
  EXPECT_GT(r.fixes_fused, 0u);
  EXPECT_EQ(r.allocations, 0u);
  EXPECT_GT(test::g_allocations, 0u);  // the hook counts: the simulation around it allocates
}

TEST(Navigator, PositionFixesGiveMetreLevelAccuracy) {
  const NavRun r = fly(600.0, true, 4);
  std::printf("mag + fixes 600 s: DRMS %.2f m (free INS %.1f m), NEES(N,E) %.2f, fixes fused %zu\n", r.drms, r.ins_drms,
              r.nees_pos, r.fixes_fused);
  EXPECT_LT(r.drms, 5.0);
  EXPECT_GT(r.fixes_fused, 300u);
  EXPECT_LT(r.nees_pos, 6.0);
}

// GIVEN the map error model (NavigatorOptions::use_map_sigma)
// WHEN two updates lie Δs apart on a map of 1σ σ_map
// THEN R is the sensor's and the unresolved field's variance, and the bias
//      covariance grows by σ_map² (1 − e^(−2Δs/L)): the increment of a
//      Gauss-Markov process over distance.
TEST(MapErrorModel, RAndTheBiasIncrementOverDistance) {
  NavigatorOptions o;
  o.mag_sensor_noise_nT = 0.1;
  o.map_unresolved_nT = 0.2;
  o.map_error_length_m = 400.0;
  const geo::Lla a{0.68, -1.66, 300.0};
  const geo::Lla b = geo::nedToLla(Vec3(300.0, 400.0, 0.0), a);  // 500 m away
  const MapErrorModel first = mapErrorModel(o, 0.5, a, std::nullopt);
  EXPECT_NEAR(first.R_nT2, 0.05, 1e-15);
  EXPECT_EQ(first.bias_increment_nT2, 0.0);
  const MapErrorModel e = mapErrorModel(o, 0.5, b, a);
  EXPECT_NEAR(e.bias_increment_nT2, 0.25 * (1.0 - std::exp(-2.0 * 500.0 / 400.0)), 1e-9);
  // Far apart the map errors are independent: the increment is the whole variance.
  const geo::Lla far = geo::nedToLla(Vec3(20000.0, 0.0, 0.0), a);
  EXPECT_NEAR(mapErrorModel(o, 0.5, far, a).bias_increment_nT2, 0.25, 1e-12);
  // Height differences do not count as distance along the map.
  const geo::Lla up{a.lat_rad, a.lon_rad, 900.0};
  EXPECT_NEAR(mapErrorModel(o, 0.5, up, a).bias_increment_nT2, 0.0, 1e-12);

  // Applied: off by default (nothing changes), on it sets R and grows P_bb only.
  filter::Eskf kf(filter::StateMat::Identity());
  std::optional<geo::Lla> last = a;
  double R = 0.16;
  applyMapErrorModel(o, 0.5, b, last, R, kf);
  EXPECT_EQ(R, 0.16);
  EXPECT_EQ(kf.P(), filter::StateMat::Identity());
  o.use_map_sigma = true;
  applyMapErrorModel(o, 0.5, b, last, R, kf);
  EXPECT_NEAR(R, 0.05, 1e-15);
  filter::StateMat expected = filter::StateMat::Identity();
  expected(filter::st::kMagBias.idx, filter::st::kMagBias.idx) += e.bias_increment_nT2;
  EXPECT_TRUE(kf.P().isApprox(expected, 1e-15));
  ASSERT_TRUE(last);
  EXPECT_EQ(last->lat_rad, b.lat_rad);
  // A map without a 1σ (NaN) leaves R as it was.
  R = 0.16;
  applyMapErrorModel(o, std::numeric_limits<double>::quiet_NaN(), a, last, R, kf);
  EXPECT_EQ(R, 0.16);
}

namespace {

/// A navigator at rest on the parabola map of the tests below (the anomaly
/// given directly, no main field), with a 100 m position 1σ.
struct Bench {
  std::shared_ptr<const mag::MapStack> maps;
  ins::NavState start;
  NavigatorOptions o;
};

Bench bench(const std::function<double(double, double)>& f) {
  Bench b;
  b.maps = std::make_shared<const mag::MapStack>(test::functionStack(f));
  b.start.lla = test::centrePlus(*b.maps, 0.0, 0.0);
  b.start.q_n_b = Quat::Identity();
  b.o.mag_is_anomaly = true;
  b.o.mag_linearization = MagLinearization::kLocal;  // the tangent plane: what the iterations refine
  b.o.init_pos_sigma_m = 100.0;
  b.o.mag_bias_sigma_nT = 0.01;
  b.o.mag_noise_nT = 0.01;
  b.o.gate_probability = 0.0;
  b.o.baro_bias_sigma_m = 1e-3;
  b.o.baro_noise_m = 0.01;
  return b;
}

/// The navigator of `b` with its height pinned by one barometer update (1 cm),
/// so that only the horizontal position enters the magnetometer's update.
std::unique_ptr<Navigator> pinned(const Bench& b) {
  auto nav = std::make_unique<Navigator>(b.start, b.o, b.maps,
                                         std::make_shared<mag::MainField>(mag::MainField::dipoleFallback()));
  BaroSample s;
  s.t = b.start.t;
  s.alt_m = b.start.lla.h_m;
  EXPECT_TRUE(nav->updateBaro(s).accepted);
  return nav;
}

}  // namespace

// GIVEN a magnetic bias set to −200 nT (a compensation level)
// WHEN 600 s (one τ of its Gauss-Markov model) pass without a magnetometer update
// THEN the estimate is still −200 nT: a level is a constant, only the
// Gauss-Markov part decays (it used to decay to −200/e = −73.6 nT, 0.3 nT/s at
// first, which the filter could only follow by moving along the map).
TEST(Navigator, AMagneticLevelDoesNotDecay) {
  Bench b = bench([](double n, double) { return 0.01 * n; });
  b.o.mag_bias_tau_s = 600.0;
  Navigator nav(b.start, b.o, b.maps, std::make_shared<mag::MainField>(mag::MainField::dipoleFallback()));
  nav.setMagBias(-200.0);
  ImuSample s;
  s.dt = Time::fromSeconds(0.01);
  s.dv_b = Vec3(0.0, 0.0, -9.80 * 0.01);
  for (int k = 1; k <= 60000; ++k) {
    s.t = Time::fromSeconds(0.01 * k);
    nav.imu(s);
    if (k % 100 == 0) {
      BaroSample bs;
      bs.t = s.t;
      bs.alt_m = 300.0;
      nav.updateBaro(bs);
    }
  }
  EXPECT_EQ(nav.magBias(), -200.0);
}

// GIVEN the map f = 0.1 N + 5e-4 N² [nT, N in m] on 25 m cells, the estimate
// at N = 0 with 100 m 1σ and the truth at N = 100 m (f = 15 nT), a
// measurement of 0.01 nT noise
// WHEN one scalar update is made as an EKF and as an iterated EKF
// THEN the EKF, on the first cell's slope 0.1125 nT/m, moves
// 15/0.1125 = 133.3 m; the iterated update lands on the truth (its fixed point
// solves f(N) = 15 up to the prior's pull, 2e-7 of the measurement's weight).
TEST(Navigator, TheIteratedUpdateFollowsTheMapsCurvature) {
  auto f = [](double n, double) { return 0.1 * n + 5e-4 * n * n; };
  double north[2];
  for (int it : {1, 8}) {
    Bench b = bench(f);
    b.o.mag_update_iterations = it;
    auto nav = pinned(b);
    const auto r = nav->updateScalarMag(b.start.t, f(100.0, 0.0));
    ASSERT_TRUE(r.accepted);
    north[it == 1 ? 0 : 1] = geo::llaToNed(nav->state().lla, b.start.lla).x();
  }
  std::printf("one update from N = 0 towards the truth at 100 m: EKF %.2f m, iterated %.2f m\n", north[0], north[1]);
  EXPECT_NEAR(north[0], 133.3, 0.5);
  EXPECT_NEAR(north[1], 100.0, 0.1);
}

// GIVEN the same parabola and the iterated update
// WHEN the first linearization's innovation is outside the χ² gate
// THEN the update is refused with the gate's report, as the EKF refuses it.
TEST(Navigator, TheIteratedUpdateIsGatedOnItsFirstLinearization) {
  auto f = [](double n, double) { return 0.1 * n + 5e-4 * n * n; };
  for (int it : {1, 8}) {
    Bench b = bench(f);
    b.o.mag_update_iterations = it;
    b.o.gate_probability = 0.999;
    auto nav = pinned(b);
    // √S = 0.1125 nT/m · 100 m = 11.25 nT: 60 nT is 5.3 σ (NIS 28.4 > 10.8).
    const auto r = nav->updateScalarMag(b.start.t, 60.0);
    EXPECT_FALSE(r.accepted) << it;
    EXPECT_EQ(r.reason, filter::RejectReason::kGate) << it;
    EXPECT_NEAR(r.nis, 3600.0 / (0.1125 * 0.1125 * 1e4), 0.05) << it;
    EXPECT_EQ(nav->state().lla.lat_rad, b.start.lla.lat_rad) << it;
  }
}

}  // namespace magvis::engine
