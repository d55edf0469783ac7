#include "magvis/filter/mpf.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <thread>

namespace magvis::filter {

namespace {

// SplitMix64 (Steele, Lea & Flood 2014): the chunk generators' seeds from
// (seed, step, chunk), far apart for neighbouring arguments.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::mt19937_64 generator(std::uint64_t seed, std::uint64_t step, std::uint64_t chunk) {
  return std::mt19937_64(mix(mix(mix(seed) ^ step) ^ chunk));
}

constexpr std::uint64_t kResampleStream = ~0ull;  // the systematic draw's own stream

Result<void> checkOptions(const MpfOptions& o) {
  if (o.particles < 1 || o.particles > 10'000'000)
    return Error{"particle filter: particles " + std::to_string(o.particles) + " (expected 1 .. 1e7)"};
  if (!(o.resample_ess >= 0.0 && o.resample_ess <= 1.0))
    return Error{"particle filter: resample_ess " + std::to_string(o.resample_ess) + " (expected 0 .. 1)"};
  if (!(o.roughening >= 0.0 && o.roughening <= 10.0))
    return Error{"particle filter: roughening " + std::to_string(o.roughening) + " (expected 0 .. 10)"};
  if (o.threads < 1 || o.threads > 256)
    return Error{"particle filter: threads " + std::to_string(o.threads) + " (expected 1 .. 256)"};
  return {};
}

}  // namespace

Result<MarginalizedParticleFilter> MarginalizedParticleFilter::create(const VecX& x0, const MatX& P0, int pos_n,
                                                                      int pos_e, const MpfOptions& o) {
  auto f = createInBox(x0, P0, pos_n, pos_e, 0.0, 0.0, o);
  if (!f) return f;
  // The x_n marginal drawn, and x̂_l conditioned on each draw.
  MarginalizedParticleFilter& m = *f;
  const int L = m.n_ - 2;
  Mat2 Pnn;
  Pnn << P0(pos_n, pos_n), P0(pos_n, pos_e), P0(pos_e, pos_n), P0(pos_e, pos_e);
  MatX Pln(L, 2);
  for (int a = 0; a < L; ++a) {
    Pln(a, 0) = P0(m.lin_[static_cast<std::size_t>(a)], pos_n);
    Pln(a, 1) = P0(m.lin_[static_cast<std::size_t>(a)], pos_e);
  }
  Eigen::LLT<Mat2> llt(Pnn);
  if (llt.info() != Eigen::Success)
    return Error{"particle filter: the prior's horizontal position covariance is not positive definite"};
  const Mat2 Lc = llt.matrixL();
  const MatX G = llt.solve(Pln.transpose()).transpose();  // Pln Pnn⁻¹
  m.P_ -= G * Pln.transpose();
  m.P_ = 0.5 * (m.P_ + m.P_.transpose());
  const Vec2 x0n(x0(pos_n), x0(pos_e));
  m.forChunks([&](int chunk, int first, int last) {
    std::mt19937_64 rng = generator(m.o_.seed, 0, static_cast<std::uint64_t>(chunk));
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int i = first; i < last; ++i) {
      const Vec2 d = Lc * Vec2(gauss(rng), gauss(rng));
      m.xn_[static_cast<std::size_t>(i)] = x0n + d;
      m.xl_[static_cast<std::size_t>(i)] += G * d;
    }
  });
  return f;
}

Result<MarginalizedParticleFilter> MarginalizedParticleFilter::createInBox(const VecX& x0, const MatX& P0, int pos_n,
                                                                           int pos_e, double half_n_m, double half_e_m,
                                                                           const MpfOptions& o) {
  if (auto e = checkOptions(o); !e) return e.error();
  const auto n = static_cast<int>(x0.size());
  if (n < 3 || P0.rows() != n || P0.cols() != n)
    return Error{"particle filter: a state of " + std::to_string(n) + " values with a " + std::to_string(P0.rows()) +
                 " x " + std::to_string(P0.cols()) + " covariance (expected n >= 3 and n x n)"};
  if (pos_n < 0 || pos_e < 0 || pos_n >= n || pos_e >= n || pos_n == pos_e)
    return Error{"particle filter: position indices " + std::to_string(pos_n) + ", " + std::to_string(pos_e) +
                 " (expected two different states of " + std::to_string(n) + ")"};
  if (!x0.allFinite() || !P0.allFinite()) return Error{"particle filter: a prior with non-finite values"};
  if (!(half_n_m >= 0.0 && half_e_m >= 0.0 && std::isfinite(half_n_m) && std::isfinite(half_e_m)))
    return Error{"particle filter: a box of half-widths " + std::to_string(half_n_m) + ", " + std::to_string(half_e_m) +
                 " m (expected finite, >= 0)"};
  MarginalizedParticleFilter m;
  m.o_ = o;
  m.n_ = n;
  m.pn_ = pos_n;
  m.pe_ = pos_e;
  for (int k = 0; k < n; ++k)
    if (k != pos_n && k != pos_e) m.lin_.push_back(k);
  const int L = n - 2;
  VecX x0l(L);
  m.P_.resize(L, L);
  for (int a = 0; a < L; ++a) {
    x0l(a) = x0(m.lin_[static_cast<std::size_t>(a)]);
    for (int b = 0; b < L; ++b)
      m.P_(a, b) = P0(m.lin_[static_cast<std::size_t>(a)], m.lin_[static_cast<std::size_t>(b)]);
  }
  m.P_ = 0.5 * (m.P_ + m.P_.transpose());
  Eigen::LLT<MatX> lp(m.P_);
  if (lp.info() != Eigen::Success)
    return Error{"particle filter: the prior's covariance of the other states is not positive definite"};
  const auto N = static_cast<std::size_t>(o.particles);
  m.xn_.assign(N, Vec2(x0(pos_n), x0(pos_e)));
  m.xl_.assign(N, x0l);
  m.w_.assign(N, 1.0 / static_cast<double>(N));
  if (half_n_m > 0.0 || half_e_m > 0.0) {
    m.forChunks([&](int chunk, int first, int last) {
      std::mt19937_64 rng = generator(m.o_.seed, 0, static_cast<std::uint64_t>(chunk));
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (int i = first; i < last; ++i) {
        const double a = u(rng), b = u(rng);
        m.xn_[static_cast<std::size_t>(i)] += Vec2(half_n_m * a, half_e_m * b);
      }
    });
  }
  m.step_ = 1;
  return m;
}

void MarginalizedParticleFilter::forChunks(const std::function<void(int, int, int)>& fn) const {
  const int N = particles();
  const int chunks = (N + kChunk - 1) / kChunk;
  auto run = [&](int c) { fn(c, c * kChunk, std::min(N, (c + 1) * kChunk)); };
  const int workers = std::min(o_.threads, chunks);
  if (workers <= 1) {
    for (int c = 0; c < chunks; ++c) run(c);
    return;
  }
  std::atomic<int> next{0};
  auto loop = [&] {
    for (int c = next++; c < chunks; c = next++) run(c);
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  for (int t = 1; t < workers; ++t) pool.emplace_back(loop);
  loop();
  for (auto& t : pool) t.join();
}

void MarginalizedParticleFilter::predict(const MatX& Phi, const MatX& Qd) {
  const int L = n_ - 2;
  const int idx_n[2] = {pn_, pe_};
  Mat2 Fnn, Qnn;
  MatX Fnl(2, L), Fln(L, 2), Fll(L, L), Qln(L, 2), Qll(L, L);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      Fnn(r, c) = Phi(idx_n[r], idx_n[c]);
      Qnn(r, c) = Qd(idx_n[r], idx_n[c]);
    }
    for (int b = 0; b < L; ++b) Fnl(r, b) = Phi(idx_n[r], lin_[static_cast<std::size_t>(b)]);
  }
  for (int a = 0; a < L; ++a) {
    const int ia = lin_[static_cast<std::size_t>(a)];
    for (int c = 0; c < 2; ++c) {
      Fln(a, c) = Phi(ia, idx_n[c]);
      Qln(a, c) = Qd(ia, idx_n[c]);
    }
    for (int b = 0; b < L; ++b) {
      Fll(a, b) = Phi(ia, lin_[static_cast<std::size_t>(b)]);
      Qll(a, b) = Qd(ia, lin_[static_cast<std::size_t>(b)]);
    }
  }
  const MatX FnlP = Fnl * P_;
  Mat2 Nm = FnlP * Fnl.transpose() + Qnn;
  Nm = 0.5 * (Nm + Nm.transpose());
  const MatX M = Fll * FnlP.transpose() + Qln;  // Φ_ll P Φ_nlᵀ + Q_ln
  MatX V = Fll * P_ * Fll.transpose() + Qll;
  Eigen::LLT<Mat2> llt(Nm);
  Mat2 Lc = Mat2::Zero();
  MatX G = MatX::Zero(L, 2);
  if (llt.info() == Eigen::Success && Nm.trace() > 0.0) {
    Lc = llt.matrixL();
    G = llt.solve(M.transpose()).transpose();
    V -= G * M.transpose();  // G N Gᵀ = M N⁻¹ Mᵀ
  }
  P_ = 0.5 * (V + V.transpose());
  const std::uint64_t step = step_++;
  forChunks([&](int chunk, int first, int last) {
    std::mt19937_64 rng = generator(o_.seed, step, static_cast<std::uint64_t>(chunk));
    std::normal_distribution<double> gauss(0.0, 1.0);
    VecX ml(L);
    for (int i = first; i < last; ++i) {
      Vec2& xn = xn_[static_cast<std::size_t>(i)];
      VecX& xl = xl_[static_cast<std::size_t>(i)];
      const Vec2 mn = Fnn * xn + Fnl * xl;
      ml.noalias() = Fln * xn;
      ml.noalias() += Fll * xl;
      const Vec2 d = Lc * Vec2(gauss(rng), gauss(rng));
      xn = mn + d;
      xl = ml;
      xl.noalias() += G * d;
    }
  });
}

Result<MpfUpdate> MarginalizedParticleFilter::update(const VecX& y, const Predict& g, const MatX& H, const MatX& R) {
  const auto m = static_cast<int>(y.size());
  const int L = n_ - 2;
  if (m < 1 || H.rows() != m || H.cols() != n_ || R.rows() != m || R.cols() != m)
    return Error{"particle filter update: " + std::to_string(m) + " values, H " + std::to_string(H.rows()) + " x " +
                 std::to_string(H.cols()) + ", R " + std::to_string(R.rows()) + " x " + std::to_string(R.cols()) +
                 " (expected m >= 1, H m x " + std::to_string(n_) + ", R m x m)"};
  if (!y.allFinite() || !H.allFinite() || !R.allFinite())
    return Error{"particle filter update: non-finite measurement, H or R"};
  if (H.col(pn_).cwiseAbs().maxCoeff() > 0.0 || H.col(pe_).cwiseAbs().maxCoeff() > 0.0)
    return Error{"particle filter update: H has entries in the position columns (the position enters through g)"};
  MatX Hl(m, L);
  for (int b = 0; b < L; ++b) Hl.col(b) = H.col(lin_[static_cast<std::size_t>(b)]);
  const MatX PHt = P_ * Hl.transpose();
  MatX S = Hl * PHt + R;
  S = 0.5 * (S + S.transpose());
  Eigen::LLT<MatX> ls(S);
  if (ls.info() != Eigen::Success) return Error{"particle filter update: H P Hᵀ + R is not positive definite"};
  const MatX K = ls.solve(PHt.transpose()).transpose();  // P Hᵀ S⁻¹

  const std::size_t N = w_.size();
  std::vector<double> logl(N, 0.0);
  std::vector<char> on(N, 0);
  std::vector<VecX> resid(N);
  forChunks([&](int, int first, int last) {
    VecX gv(m);
    for (int i = first; i < last; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (!g(xn_[k], gv) || gv.size() != m || !gv.allFinite()) continue;
      VecX r = y - gv;
      r.noalias() -= Hl * xl_[k];
      logl[k] = -0.5 * r.dot(ls.solve(r));
      resid[k] = std::move(r);
      on[k] = 1;
    }
  });
  MpfUpdate u;
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < N; ++k)
    if (on[k])
      worst = std::min(worst, logl[k]);
    else
      ++u.off_map;
  if (!std::isfinite(worst)) return u;  // no particle on the map: nothing learnt
  // New weights w_i ∝ w_i ℓ_i, in logs against the largest.
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < N; ++k) {
    if (!on[k]) logl[k] = worst;
    top = std::max(top, std::log(w_[k]) + logl[k]);
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < N; ++k) {
    w_[k] = std::exp(std::log(w_[k]) + logl[k] - top);
    sum += w_[k];
  }
  for (double& w : w_) w /= sum;
  const double logdet = 2.0 * ls.matrixLLT().diagonal().array().log().sum();
  u.log_likelihood = top + std::log(sum) - 0.5 * (logdet + m * std::log(2.0 * M_PI));
  forChunks([&](int, int first, int last) {
    for (int i = first; i < last; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (on[k]) xl_[k].noalias() += K * resid[k];
    }
  });
  P_ -= K * PHt.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  u.used = true;
  u.ess = ess();
  if (u.ess < o_.resample_ess * static_cast<double>(N)) {
    resample();
    u.resampled = true;
  }
  return u;
}

void MarginalizedParticleFilter::resample() {
  const std::size_t N = w_.size();
  const std::uint64_t step = step_++;
  std::mt19937_64 rng = generator(o_.seed, step, kResampleStream);
  const double u0 = std::uniform_real_distribution<double>(0.0, 1.0)(rng) / static_cast<double>(N);
  std::vector<Vec2> xn(N);
  std::vector<VecX> xl(N);
  double c = w_[0];
  std::size_t j = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const double u = u0 + static_cast<double>(i) / static_cast<double>(N);
    while (u > c && j + 1 < N) c += w_[++j];
    xn[i] = xn_[j];
    xl[i] = xl_[j];
  }
  xn_ = std::move(xn);
  xl_ = std::move(xl);
  std::fill(w_.begin(), w_.end(), 1.0 / static_cast<double>(N));
  if (!(o_.roughening > 0.0)) return;
  Vec2 lo = xn_[0], hi = xn_[0];
  for (const Vec2& p : xn_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec2 sigma = o_.roughening * (hi - lo) / std::sqrt(static_cast<double>(N));  // K E N^(-1/d), d = 2
  forChunks([&](int chunk, int first, int last) {
    std::mt19937_64 r = generator(o_.seed, step, static_cast<std::uint64_t>(chunk));
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int i = first; i < last; ++i) {
      const double a = gauss(r), b = gauss(r);
      xn_[static_cast<std::size_t>(i)] += Vec2(sigma.x() * a, sigma.y() * b);
    }
  });
}

double MarginalizedParticleFilter::ess() const {
  double s = 0.0;
  for (double w : w_) s += w * w;
  return s > 0.0 ? 1.0 / s : 0.0;
}

Vec2 MarginalizedParticleFilter::positionMean() const {
  Vec2 m = Vec2::Zero();
  for (std::size_t k = 0; k < w_.size(); ++k) m += w_[k] * xn_[k];
  return m;
}

Mat2 MarginalizedParticleFilter::positionCovariance() const {
  const Vec2 m = positionMean();
  Mat2 c = Mat2::Zero();
  for (std::size_t k = 0; k < w_.size(); ++k) {
    const Vec2 d = xn_[k] - m;
    c += w_[k] * d * d.transpose();
  }
  return c;
}

VecX MarginalizedParticleFilter::mean() const {
  const int L = n_ - 2;
  VecX ml = VecX::Zero(L);
  for (std::size_t k = 0; k < w_.size(); ++k) ml += w_[k] * xl_[k];
  const Vec2 mn = positionMean();
  VecX x(n_);
  x(pn_) = mn.x();
  x(pe_) = mn.y();
  for (int a = 0; a < L; ++a) x(lin_[static_cast<std::size_t>(a)]) = ml(a);
  return x;
}

MatX MarginalizedParticleFilter::covariance() const {
  const int L = n_ - 2;
  const VecX x = mean();
  const Vec2 mn(x(pn_), x(pe_));
  VecX ml(L);
  for (int a = 0; a < L; ++a) ml(a) = x(lin_[static_cast<std::size_t>(a)]);
  // In the split order [x_n; x_l], then put back in the state's order.
  MatX c = MatX::Zero(n_, n_);
  c.bottomRightCorner(L, L) = P_;
  VecX d(n_);
  for (std::size_t k = 0; k < w_.size(); ++k) {
    d.head<2>() = xn_[k] - mn;
    d.tail(L) = xl_[k] - ml;
    c.noalias() += w_[k] * d * d.transpose();
  }
  std::vector<int> order{pn_, pe_};
  order.insert(order.end(), lin_.begin(), lin_.end());
  MatX out(n_, n_);
  for (int a = 0; a < n_; ++a)
    for (int b = 0; b < n_; ++b) out(order[static_cast<std::size_t>(a)], order[static_cast<std::size_t>(b)]) = c(a, b);
  return out;
}

}  // namespace magvis::filter
