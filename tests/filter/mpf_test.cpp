// The marginalized particle filter: on a linear-Gaussian model it is the
// Kalman filter (mean and covariance within their Monte Carlo error); on a
// map started kilometres off it finds the position; its draws do not
// depend on the number of threads; bad models are refused.
#include "magvis/filter/mpf.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace magvis::filter {
namespace {

// State [pN, pE, vN, vE, b]: p += v dt, v a random walk, b a first-order
// Gauss-Markov bias; the position and velocity noises correlated through
// the integration (the cross terms of Q_d).
struct Model {
  double dt = 1.0, qv = 0.04, tau = 50.0, sb = 2.0;
  MatX Phi() const {
    MatX F = MatX::Identity(5, 5);
    F(0, 2) = F(1, 3) = dt;
    F(4, 4) = std::exp(-dt / tau);
    return F;
  }
  MatX Qd() const {
    MatX Q = MatX::Zero(5, 5);
    for (int k = 0; k < 2; ++k) {
      Q(k, k) = qv * dt * dt * dt / 3.0;
      Q(k, k + 2) = Q(k + 2, k) = qv * dt * dt / 2.0;
      Q(k + 2, k + 2) = qv * dt;
    }
    const double a = std::exp(-dt / tau);
    Q(4, 4) = sb * sb * (1.0 - a * a);
    return Q;
  }
};

// y = [pN + b, pE] with 1σ 3 m: the position through g, the bias through H.
TEST(MarginalizedParticleFilter, IsTheKalmanFilterOnALinearGaussianModel) {
  const Model mdl;
  VecX x0 = VecX::Zero(5);
  x0 << 10.0, -20.0, 1.0, 0.5, 0.0;
  MatX P0 = MatX::Zero(5, 5);
  P0.diagonal() << 400.0, 400.0, 1.0, 1.0, 4.0;
  P0(0, 2) = P0(2, 0) = 10.0;  // correlated prior: the draw's conditioning is exercised
  MpfOptions o;
  o.particles = 50000;
  o.roughening = 0.0;  // roughening widens the spread; the bootstrap draws alone
  o.seed = 3;
  auto f = MarginalizedParticleFilter::create(x0, P0, 0, 1, o);
  ASSERT_TRUE(f) << f.error().message;
  VecX x = x0;
  MatX P = P0;
  const MatX F = mdl.Phi(), Q = mdl.Qd();
  MatX H = MatX::Zero(2, 5), Hk = MatX::Zero(2, 5);
  H(0, 4) = 1.0;  // the bias, linear
  Hk(0, 0) = Hk(0, 4) = Hk(1, 1) = 1.0;
  const MatX R = MatX::Identity(2, 2) * 9.0;
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    f->predict(F, Q);
    x = F * x;
    P = F * P * F.transpose() + Q;
    VecX y(2);
    y << 12.0 + k + 3.0 * g(rng), -15.0 + 0.5 * k + 3.0 * g(rng);
    auto u = f->update(
        y,
        [](const Vec2& xn, VecX& out) {
          out = VecX(2);
          out << xn.x(), xn.y();
          return true;
        },
        H, R);
    ASSERT_TRUE(u) << u.error().message;
    ASSERT_TRUE(u->used);
    const MatX S = Hk * P * Hk.transpose() + R;
    const MatX K = P * Hk.transpose() * S.inverse();
    x += K * (y - Hk * x);
    P = (MatX::Identity(5, 5) - K * Hk) * P;
  }
  const VecX m = f->mean();
  const MatX C = f->covariance();
  const double ess = f->ess();
  std::printf("effective sample size %.0f of 50000\n", ess);
  for (int i = 0; i < 5; ++i) {
    std::printf("state %d: mean %.4f (Kalman %.4f), variance %.4f (Kalman %.4f)\n", i, m(i), x(i), C(i, i), P(i, i));
    // The weighted mean's Monte Carlo 1σ is √(P_ii / ESS) for the particle
    // parts; 5 of them, and the variance within 5 % (measured within 1.6 %).
    EXPECT_NEAR(m(i), x(i), 5.0 * std::sqrt(P(i, i) / ess) + 1e-9) << "state " << i;
    EXPECT_NEAR(C(i, i), P(i, i), 0.05 * P(i, i)) << "state " << i;
  }
  EXPECT_NEAR(C(0, 2), P(0, 2), 0.15 * std::sqrt(P(0, 0) * P(2, 2)));
  EXPECT_NEAR(C(0, 4), P(0, 4), 0.15 * std::sqrt(P(0, 0) * P(4, 4)));
  EXPECT_TRUE(C.isApprox(C.transpose(), 1e-12));
}

// A field of 40 Gaussian bumps (60-250 nT, 300-1200 m wide) over 20 km,
// gridded every 25 m over 24 km and read bilinearly (truth and particles).
struct Field {
  static constexpr double kHalf = 12000.0, kStep = 25.0;
  static constexpr int kN = 961;
  std::vector<double> grid;
  explicit Field(std::uint32_t seed) : grid(static_cast<std::size_t>(kN) * kN) {
    std::mt19937 r(seed);
    std::uniform_real_distribution<double> pos(-10000.0, 10000.0), amp(60.0, 250.0), wid(300.0, 1200.0);
    std::vector<Vec2> c;
    std::vector<double> a, s;
    for (int k = 0; k < 40; ++k) {
      c.emplace_back(pos(r), pos(r));
      a.push_back((k % 2 ? -1.0 : 1.0) * amp(r));
      s.push_back(wid(r));
    }
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) {
        const Vec2 p(-kHalf + i * kStep, -kHalf + j * kStep);
        double f = 0.0;
        for (std::size_t k = 0; k < c.size(); ++k)
          f += a[k] * std::exp(-0.5 * (p - c[k]).squaredNorm() / (s[k] * s[k]));
        grid[static_cast<std::size_t>(i) * kN + j] = f;
      }
  }
  double at(const Vec2& p) const {
    const double u = std::clamp((p.x() + kHalf) / kStep, 0.0, kN - 1.001);
    const double v = std::clamp((p.y() + kHalf) / kStep, 0.0, kN - 1.001);
    const int i = static_cast<int>(u), j = static_cast<int>(v);
    const double fu = u - i, fv = v - j;
    const double* g = &grid[static_cast<std::size_t>(i) * kN + j];
    return (1 - fu) * ((1 - fv) * g[0] + fv * g[1]) + fu * ((1 - fv) * g[kN] + fv * g[kN + 1]);
  }
};

const Field& field() {
  static const Field f(5);
  return f;
}

// Lines flown at 60 m/s, the navigation 1.5 km and 1.2 km off at the start
// (a 2 km 1σ prior), 2000 particles, a 1 nT magnetometer at 5 Hz with a
// bias: the particles find the position within 10 minutes (measured 8.8,
// 45.2 and 13.1 m off for seeds 1-3, their DRMS 1σ 21.5, 19.8, 22.1 m).
double flyFromFarOff(std::uint64_t seed, int threads, int steps = 3000, Vec2* final_mean = nullptr,
                     double* sigma = nullptr) {
  const Field& map = field();
  const Model mdl{0.2, 1e-4, 600.0, 5.0};
  VecX x0 = VecX::Zero(5);
  MatX P0 = MatX::Zero(5, 5);
  P0.diagonal() << 2000.0 * 2000.0, 2000.0 * 2000.0, 0.01, 0.01, 25.0;
  MpfOptions o;
  o.particles = 2000;
  o.seed = seed;
  o.threads = threads;
  auto f = MarginalizedParticleFilter::create(x0, P0, 0, 1, o);
  EXPECT_TRUE(f) << f.error().message;
  if (!f) return 1e9;
  Vec2 err(1500.0, -1200.0);  // truth − navigation
  const double bias = 3.0;
  std::mt19937 rng(static_cast<std::uint32_t>(seed) + 100);
  std::normal_distribution<double> g(0.0, 1.0);
  MatX H = MatX::Zero(1, 5);
  H(0, 4) = 1.0;
  const MatX R = MatX::Identity(1, 1) * 1.0;
  const MatX F = mdl.Phi(), Q = mdl.Qd();
  Vec2 truth(-6000.0, -6000.0);
  for (int k = 0; k < steps; ++k) {  // 3000: 600 s at 5 Hz
    const double t = k * mdl.dt;
    const int leg = static_cast<int>(t / 100.0);
    truth += mdl.dt * (leg % 2 ? Vec2(0.0, 60.0) : Vec2(60.0, 0.0)) * (leg % 4 < 2 ? 1.0 : -1.0);
    const Vec2 nav = truth - err;
    f->predict(F, Q);
    VecX y(1);
    y << map.at(truth) + bias + g(rng);
    auto u = f->update(
        y,
        [&](const Vec2& xn, VecX& out) {
          out = VecX::Constant(1, map.at(nav + xn));
          return true;
        },
        H, R);
    EXPECT_TRUE(u);
  }
  const Vec2 m = f->positionMean();
  if (final_mean) *final_mean = m;
  if (sigma) *sigma = std::sqrt(f->positionCovariance().trace());
  return (m - err).norm();
}

TEST(MarginalizedParticleFilter, FindsThePositionFromTwoKilometresOff) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    double sigma = 0.0;
    const double e = flyFromFarOff(seed, 1, 3000, nullptr, &sigma);
    std::printf("seed %llu: %.1f m off after 600 s, DRMS sigma %.1f m\n", static_cast<unsigned long long>(seed), e,
                sigma);
    EXPECT_LT(e, 100.0) << "seed " << seed;        // found, from 1.9 km
    EXPECT_LT(e, 4.0 * sigma) << "seed " << seed;  // and the spread says so
  }
}

TEST(MarginalizedParticleFilter, TheSameDrawsOnAnyNumberOfThreads) {
  Vec2 one, three;
  flyFromFarOff(7, 1, 300, &one);  // a minute: resampled many times
  flyFromFarOff(7, 3, 300, &three);
  EXPECT_EQ(one.x(), three.x());
  EXPECT_EQ(one.y(), three.y());
}

TEST(MarginalizedParticleFilter, RefusesBadModels) {
  const VecX x0 = VecX::Zero(5);
  MatX P0 = MatX::Identity(5, 5);
  auto same = MarginalizedParticleFilter::create(x0, P0, 1, 1);
  ASSERT_FALSE(same);
  EXPECT_NE(same.error().message.find("position indices 1, 1"), std::string::npos) << same.error().message;
  MpfOptions o;
  o.particles = 0;
  auto none = MarginalizedParticleFilter::create(x0, P0, 0, 1, o);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("particles 0"), std::string::npos);
  MatX bad = P0;
  bad(3, 3) = -1.0;
  auto neg = MarginalizedParticleFilter::create(x0, bad, 0, 1);
  ASSERT_FALSE(neg);
  EXPECT_NE(neg.error().message.find("not positive definite"), std::string::npos);
  auto f = MarginalizedParticleFilter::create(x0, P0, 0, 1);
  ASSERT_TRUE(f);
  MatX H = MatX::Zero(1, 5);
  H(0, 0) = 1.0;  // the position through H: refused
  auto u = f->update(
      VecX::Zero(1), [](const Vec2&, VecX& g) { return g = VecX::Zero(1), true; }, H, MatX::Identity(1, 1));
  ASSERT_FALSE(u);
  EXPECT_NE(u.error().message.find("position columns"), std::string::npos);
  // Every particle off the map: nothing learnt, nothing changed.
  H(0, 0) = 0.0;
  const std::vector<Vec2> before = f->positions();
  auto off = f->update(
      VecX::Zero(1), [](const Vec2&, VecX&) { return false; }, H, MatX::Identity(1, 1));
  ASSERT_TRUE(off);
  EXPECT_FALSE(off->used);
  EXPECT_EQ(off->off_map, 2000);
  EXPECT_EQ(f->positions(), before);
}

}  // namespace
}  // namespace magvis::filter
