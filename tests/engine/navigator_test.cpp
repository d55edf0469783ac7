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

// GIVEN the map error state (NavigatorOptions::map_error_sigma_nT, _length_m)
// WHEN the error model is discretized over dt at a velocity v
// THEN the map error is a Gauss-Markov process over the horizontal distance
//      |v_h|·dt: Φ = e^(−Δs/L), Q = σ² (1 − Φ²); a climb or a stationary
//      aircraft does not change it; the map's 1σ replaces σ when given; and
//      with use_map_sigma R is the sensor's and the unresolved field's.
TEST(MapErrorModel, AGaussMarkovProcessOverTheDistanceFlown) {
  NavigatorOptions o;
  o.map_error_sigma_nT = 0.3;
  o.map_error_length_m = 400.0;
  const ins::PinsonNoise n = filterNoise(o);
  ins::PinsonPoint p;
  p.lat_rad = 0.68;
  p.h_m = 300.0;
  p.f_ib_n = Vec3(0.0, 0.0, -9.8);
  p.C_n_b = Mat3::Identity();
  const int k = filter::st::kMapError.idx;
  p.v_eb_n = Vec3(30.0, 40.0, -5.0);  // 50 m/s horizontally
  auto d = errorStateDiscrete(p, n, o, 2.0);
  const double phi = std::exp(-100.0 / 400.0);
  EXPECT_NEAR(d.Phi(k, k), phi, 1e-15);
  EXPECT_NEAR(d.Qd(k, k), 0.09 * (1.0 - phi * phi), 1e-15);
  // Its own state only: no coupling with the others.
  EXPECT_EQ(d.Phi.row(k).sum(), d.Phi(k, k));
  EXPECT_EQ(d.Phi.col(k).sum(), d.Phi(k, k));
  EXPECT_EQ(d.Qd.row(k).sum(), d.Qd(k, k));
  // The map's 1σ at the point instead of the option's.
  d = errorStateDiscrete(p, n, o, 2.0, 0.5);
  EXPECT_NEAR(d.Qd(k, k), 0.25 * (1.0 - phi * phi), 1e-15);
  // A vertical climb, or an aircraft that stands, stays over the same map error.
  p.v_eb_n = Vec3(0.0, 0.0, -5.0);
  d = errorStateDiscrete(p, n, o, 2.0);
  EXPECT_EQ(d.Phi(k, k), 1.0);
  EXPECT_EQ(d.Qd(k, k), 0.0);
  // Far apart the map errors are independent: the whole variance.
  p.v_eb_n = Vec3(100.0, 0.0, 0.0);
  d = errorStateDiscrete(p, n, o, 200.0);
  EXPECT_LT(d.Phi(k, k), 1e-20);
  EXPECT_NEAR(d.Qd(k, k), 0.09, 1e-15);
  EXPECT_NEAR(initialCovariance(o)(k, k), 0.09, 1e-15);

  // The map's own 1σ: on by default, continued by g(Δz) above the map; off,
  // or a map without a 1σ there, the state's constant; the continuation's
  // 1σ in quadrature with either.
  const mag::ContinuedErrorTable g(o.map_error_length_m, 3000.0);
  EXPECT_EQ(mapErrorSigma(o, g, 0.5, 0.0, 0.0), 0.5);
  EXPECT_NEAR(mapErrorSigma(o, g, 0.5, 300.0, 0.0), 0.5 * mag::continuedErrorFactor(300.0, o.map_error_length_m), 1e-4);
  EXPECT_LT(mapErrorSigma(o, g, 0.5, 300.0, 0.0), 0.5);
  EXPECT_NEAR(mapErrorSigma(o, g, 0.3, 0.0, 0.4), 0.5, 1e-15);
  EXPECT_EQ(mapErrorSigma(o, g, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0), o.map_error_sigma_nT);
  o.use_map_sigma = false;
  EXPECT_EQ(mapErrorSigma(o, g, 0.5, 0.0, 0.0), o.map_error_sigma_nT);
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
  b.o.mag_bias_attitude_sigma_nT = 0.0;
  b.o.map_error_sigma_nT = 0.0;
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
// THEN the EKF, on the map's slope at N = 0 (0.1 nT/m, the bicubic map's
// exactly), moves 15/0.1 = 150 m; the iterated update lands on the truth (its fixed point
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
  EXPECT_NEAR(north[0], 150.0, 0.5);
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
    // √S = 0.1 nT/m · 100 m = 10 nT: 60 nT is 6 σ (NIS 36 > 10.8).
    const auto r = nav->updateScalarMag(b.start.t, 60.0);
    EXPECT_FALSE(r.accepted) << it;
    EXPECT_EQ(r.reason, filter::RejectReason::kGate) << it;
    EXPECT_NEAR(r.nis, 3600.0 / (0.1 * 0.1 * 1e4), 0.05) << it;
    EXPECT_EQ(nav->state().lla.lat_rad, b.start.lla.lat_rad) << it;
  }
}

// GIVEN a flat map read 0.5 nT low where the aircraft stands, a magnetic bias
//      known to 0.01 nT and a map error of 0.3 nT 1σ
// WHEN the magnetometer reads 0.5 nT over and over
// THEN the map error state takes the offset (its prior variance 900 times
//      the bias's), the next prediction includes it, and its 1σ shrinks.
TEST(Navigator, TheMapErrorStateTakesAnOffsetTheBiasCannot) {
  Bench b = bench([](double, double) { return 0.0; });
  b.o.map_error_sigma_nT = 0.3;
  auto nav = pinned(b);
  filter::UpdateReport r;
  for (int k = 0; k < 50; ++k) r = nav->updateScalarMag(b.start.t, 0.5);
  ASSERT_TRUE(r.accepted);
  std::printf("map error %.5f nT (1 sigma %.5f), bias %.5f nT, last innovation %.2e nT\n", nav->mapError(),
              nav->sigma()[filter::st::kMapError.idx], nav->magBias(), r.innovation[0]);
  // Split by the prior variances 0.09 : 1e-4 (0.1 % to the bias).
  EXPECT_NEAR(nav->mapError(), 0.5 * 0.09 / (0.09 + 1e-4), 1e-3);
  EXPECT_NEAR(nav->magBias(), 0.5 * 1e-4 / (0.09 + 1e-4), 1e-3);
  EXPECT_LT(std::abs(r.innovation[0]), 1e-3);
  EXPECT_LT(nav->sigma()[filter::st::kMapError.idx], 0.02);
}

// GIVEN a flat map, a magnetic bias known to 0.01 nT and the χ² gate on
// WHEN the magnetometer steps by 2 nT (a load switched on) and stays there
// THEN the first readings are refused, the third (mag_step_count 3) is taken
//      as a step of the bias, fused, and the bias follows it; with the count 0
//      the step is refused throughout; readings that do not agree with one
//      level (±2 nT alternating) are never taken for a step.
TEST(Navigator, AStepOfTheBiasIsTakenAfterConsecutiveGatedReadingsAgree) {
  auto run = [](int count, const std::vector<double>& z, std::vector<bool>* accepted) {
    Bench b = bench([](double, double) { return 0.0; });
    b.o.gate_probability = 0.999;
    b.o.mag_step_count = count;
    auto nav = pinned(b);
    for (double v : z) accepted->push_back(nav->updateScalarMag(b.start.t, v).accepted);
    return std::pair{nav->magBias(), nav->magSteps()};
  };
  const std::vector<double> step{0.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0};
  std::vector<bool> a;
  const auto [bias, steps] = run(3, step, &a);
  EXPECT_EQ(a, (std::vector<bool>{true, true, false, false, true, true, true}));
  EXPECT_EQ(steps, 1u);
  EXPECT_NEAR(bias, 2.0, 0.01);
  std::vector<bool> off;
  EXPECT_EQ(run(0, step, &off).second, 0u);
  EXPECT_EQ(off, (std::vector<bool>{true, true, false, false, false, false, false}));
  std::vector<bool> alt;
  EXPECT_EQ(run(3, {0.0, 2.0, -2.0, 2.0, -2.0, 2.0}, &alt).second, 0u);
  EXPECT_EQ(alt, (std::vector<bool>{true, false, false, false, false, false}));
}

}  // namespace magvis::engine
