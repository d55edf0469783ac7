#include "magvis/sim/crustal_truth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/continuation.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

constexpr double kTolerance_m = 1e-6;  // of the area and altitude span checks
constexpr int kMaxCoarsening = 6;      // levels at most 64 × spacing_m apart

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

// In place on n values a stride apart: the coefficients c of the periodic
// cubic B-spline through them, (c[i−1] + 4 c[i] + c[i+1]) / 6 = s[i], by the
// causal and anti-causal recursions of Unser (1999, Box 2) with the pole
// z = √3 − 2 and periodic initial values (the geometric sums, truncated where
// z^k < 1e-30).
void bsplinePrefilterPeriodic(double* s, int n, std::size_t stride, std::vector<double>& tmp) {
  const double z = std::sqrt(3.0) - 2.0;
  tmp.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) tmp[static_cast<std::size_t>(i)] = s[static_cast<std::size_t>(i) * stride];
  const int terms = std::min(n, 54);
  const double wrap = 1.0 / (1.0 - std::pow(z, n));
  // Causal: c⁺[i] = s[i] + z c⁺[i−1], c⁺[0] = Σ_k z^k s[−k].
  double sum = 0.0, zk = 1.0;
  for (int k = 0; k < terms; ++k, zk *= z) sum += zk * tmp[static_cast<std::size_t>((n - k) % n)];
  tmp[0] = sum * wrap;
  for (int i = 1; i < n; ++i) tmp[static_cast<std::size_t>(i)] += z * tmp[static_cast<std::size_t>(i - 1)];
  // Anti-causal: c⁻[i] = z (c⁻[i+1] − c⁺[i]), c⁻[n−1] = −z Σ_k z^k c⁺[n−1+k].
  sum = 0.0;
  zk = 1.0;
  for (int k = 0; k < terms; ++k, zk *= z) sum += zk * tmp[static_cast<std::size_t>((n - 1 + k) % n)];
  double next = -z * sum * wrap;
  tmp[static_cast<std::size_t>(n - 1)] = next;
  for (int i = n - 2; i >= 0; --i) {
    next = z * (next - tmp[static_cast<std::size_t>(i)]);
    tmp[static_cast<std::size_t>(i)] = next;
  }
  for (int i = 0; i < n; ++i) s[static_cast<std::size_t>(i) * stride] = 6.0 * tmp[static_cast<std::size_t>(i)];
}

// Both axes of a periodic ny×nx grid.
void bsplinePrefilter2d(std::vector<double>& g, int ny, int nx) {
  std::vector<double> tmp;
  for (int i = 0; i < ny; ++i) bsplinePrefilterPeriodic(g.data() + static_cast<std::size_t>(i) * nx, nx, 1, tmp);
  for (int j = 0; j < nx; ++j) bsplinePrefilterPeriodic(g.data() + j, ny, static_cast<std::size_t>(nx), tmp);
}

// Cubic B-spline weights of the four nodes around t ∈ [0, 1) and their derivatives.
void bsplineWeights(double t, double w[4], double dw[4]) {
  const double u = 1.0 - t, t2 = t * t, t3 = t2 * t;
  w[0] = u * u * u / 6.0;
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  w[3] = t3 / 6.0;
  dw[0] = -0.5 * u * u;
  dw[1] = 0.5 * t * (3.0 * t - 4.0);
  dw[2] = 0.5 * (-3.0 * t2 + 2.0 * t + 1.0);
  dw[3] = 0.5 * t2;
}

// A level at a point: value, vertical derivative and their horizontal derivatives.
struct LevelValue {
  double f = 0.0, fN = 0.0, fE = 0.0;  // value [nT], ∂/∂north, ∂/∂east [nT/m]
  double g = 0.0, gN = 0.0, gE = 0.0;  // ∂f/∂alt [nT/m] and its horizontal derivatives [nT/m²]
};

LevelValue evalLevel(const CrustalTruth::Level& L, double north_m, double east_m) {
  const double v = north_m / L.spacing_m, u = east_m / L.spacing_m;
  const double fi = std::floor(v), fj = std::floor(u);
  double wy[4], dwy[4], wx[4], dwx[4];
  bsplineWeights(v - fi, wy, dwy);
  bsplineWeights(u - fj, wx, dwx);
  const int i0 = static_cast<int>(fi) - 1, j0 = static_cast<int>(fj) - 1;
  int cols[4];
  for (int b = 0; b < 4; ++b) cols[b] = ((j0 + b) % L.nx + L.nx) % L.nx;
  LevelValue r;
  for (int a = 0; a < 4; ++a) {
    const std::size_t row = static_cast<std::size_t>(((i0 + a) % L.ny + L.ny) % L.ny) * static_cast<std::size_t>(L.nx);
    double f = 0.0, fx = 0.0, g = 0.0, gx = 0.0;
    for (int b = 0; b < 4; ++b) {
      const double cf = L.coef[row + static_cast<std::size_t>(cols[b])];
      const double cg = L.coef_dz[row + static_cast<std::size_t>(cols[b])];
      f += wx[b] * cf;
      fx += dwx[b] * cf;
      g += wx[b] * cg;
      gx += dwx[b] * cg;
    }
    r.f += wy[a] * f;
    r.fN += dwy[a] * f;
    r.fE += wy[a] * fx;
    r.g += wy[a] * g;
    r.gN += dwy[a] * g;
    r.gE += wy[a] * gx;
  }
  const double inv = 1.0 / L.spacing_m;
  r.fN *= inv;
  r.fE *= inv;
  r.gN *= inv;
  r.gE *= inv;
  return r;
}

// Checks shared by create().
Result<void> checkOptions(const CrustalTruthOptions& o) {
  const mag::SyntheticMapOptions& b = o.base;
  auto bad = [](const std::string& what) { return Result<void>(Error{"crustal truth: " + what}); };
  if (!(o.spacing_m > 0.0) || !std::isfinite(o.spacing_m))
    return bad("spacing_m must be positive, is " + num(o.spacing_m));
  if (!(b.extent_north_m >= 2.0 * o.spacing_m) || !(b.extent_east_m >= 2.0 * o.spacing_m) ||
      !std::isfinite(b.extent_north_m) || !std::isfinite(b.extent_east_m)) {
    return bad("extent (base.extent_north_m " + num(b.extent_north_m) + " × base.extent_east_m " +
               num(b.extent_east_m) + " m) must cover at least 2 cells of spacing_m " + num(o.spacing_m) + " m");
  }
  if (!(std::abs(b.lat0_deg) < 89.0)) return bad("base.lat0_deg must be within ±89 deg, is " + num(b.lat0_deg));
  if (!std::isfinite(b.lon0_deg)) return bad("base.lon0_deg must be finite, is " + num(b.lon0_deg));
  if (!(b.rms_nT > 0.0) || !std::isfinite(b.rms_nT)) return bad("base.rms_nT must be positive, is " + num(b.rms_nT));
  if (!(b.low_activity >= 0.0 && b.low_activity <= 1.0)) {
    return bad("base.low_activity must be in [0, 1], is " + num(b.low_activity));
  }
  if (!(b.envelope_scale_m > 0.0)) return bad("base.envelope_scale_m must be positive, is " + num(b.envelope_scale_m));
  if (!std::isfinite(b.spectral_exponent)) return bad("base.spectral_exponent must be finite");
  if (b.dipoles < 0) return bad("base.dipoles must be ≥ 0, is " + std::to_string(b.dipoles));
  if (!std::isfinite(b.source_depth_m)) return bad("base.source_depth_m must be finite");
  if (!(b.dipole_depth_m + o.alt_min_m > 0.0)) {
    return bad("base.dipole_depth_m " + num(b.dipole_depth_m) + " m puts the dipoles above alt_min_m " +
               num(o.alt_min_m) + " m");
  }
  if (!(o.alt_min_m + b.source_depth_m > 0.0) || !std::isfinite(o.alt_min_m)) {
    return bad("alt_min_m " + num(o.alt_min_m) + " m must lie above the source level (base.source_depth_m " +
               num(b.source_depth_m) + " m below altitude 0)");
  }
  if (!(o.alt_max_m >= o.alt_min_m) || !std::isfinite(o.alt_max_m)) {
    return bad("alt_max_m " + num(o.alt_max_m) + " m must be ≥ alt_min_m " + num(o.alt_min_m) + " m");
  }
  if (!(b.alt_m + b.source_depth_m > 0.0) || !std::isfinite(b.alt_m)) {
    return bad("base.alt_m " + num(b.alt_m) + " m must lie above the source level (base.source_depth_m " +
               num(b.source_depth_m) + " m below altitude 0)");
  }
  if (!(o.level_ratio > 1.0) || !std::isfinite(o.level_ratio)) {
    return bad("level_ratio must be > 1, is " + num(o.level_ratio));
  }
  if (!(o.coarsen_ratio >= 0.0) || !std::isfinite(o.coarsen_ratio)) {
    return bad("coarsen_ratio must be ≥ 0, is " + num(o.coarsen_ratio));
  }
  return {};
}

}  // namespace

Result<CrustalTruth> CrustalTruth::create(const CrustalTruthOptions& o) {
  if (auto ok = checkOptions(o); !ok) return ok.error();
  const mag::SyntheticMapOptions& b = o.base;
  const double d = o.spacing_m, ds = b.source_depth_m;
  if ((b.extent_north_m / d + 1.0) * (b.extent_east_m / d + 1.0) > 64e6) {
    return Error{"crustal truth: " + num(b.extent_north_m) + " × " + num(b.extent_east_m) + " m at spacing_m " +
                 num(d) + " m exceed 64 M FFT cells"};
  }
  CrustalTruth t;
  t.o_ = o;
  t.ny_ = static_cast<int>(std::floor(b.extent_north_m / d)) + 1;
  t.nx_ = static_cast<int>(std::floor(b.extent_east_m / d)) + 1;

  // Levels: heights above the source in the ratio level_ratio, the last at
  // alt_max; spacing_m·2^j with spacing ≤ coarsen_ratio × height above the source.
  std::vector<std::pair<double, int>> plan;  // altitude, coarsening exponent j
  for (double a = o.alt_min_m;;) {
    int j = 0;
    if (!plan.empty()) {
      while (j < kMaxCoarsening && d * std::ldexp(1.0, j + 1) <= o.coarsen_ratio * (a + ds) &&
             (t.ny_ >> (j + 1)) >= 8 && (t.nx_ >> (j + 1)) >= 8) {
        ++j;
      }
      j = std::max(j, plan.back().second);
    }
    plan.emplace_back(a, j);
    if (a >= o.alt_max_m) break;
    a = std::min(o.alt_max_m, (a + ds) * o.level_ratio - ds);
    // A last step of under a tenth of the previous one: move the last level up instead.
    if (o.alt_max_m - a < 0.1 * (a - plan.back().first) && plan.size() > 1) a = o.alt_max_m;
  }
  int J = 0;
  for (const auto& p : plan) J = std::max(J, p.second);
  // FFT grid: a multiple of 2^J (every level's nodes are nodes of the fine
  // grid) whose factors are ≤ 7.
  auto fftSize = [J](int n) { return mag::nextSevenSmooth((n + (1 << J) - 1) >> J) << J; };
  t.Ny_ = fftSize(t.ny_);
  t.Nx_ = fftSize(t.nx_);
  if (static_cast<double>(t.Ny_) * t.Nx_ > 64e6) {
    return Error{"crustal truth: " + std::to_string(t.Ny_) + " × " + std::to_string(t.Nx_) + " FFT cells (spacing_m " +
                 num(d) + " m over " + num(b.extent_north_m) + " × " + num(b.extent_east_m) + " m) exceed 64 M"};
  }

  // Frame: synthesizeMap's grid at base.alt_m.
  t.lat0_rad_ = b.lat0_deg * c::kDegToRad;
  t.lon0_rad_ = b.lon0_deg * c::kDegToRad;
  const double lat_c = t.lat0_rad_ + 0.5 * b.extent_north_m / geo::metresPerRadianLat(t.lat0_rad_, b.alt_m);
  t.m_per_rad_lat_ = geo::metresPerRadianLat(lat_c, b.alt_m);
  t.m_per_rad_lon_ = geo::metresPerRadianLon(lat_c, b.alt_m);

  // Source field and dipoles, from one engine (field, envelope, dipoles).
  mag::SyntheticMapOptions fine = b;
  fine.spacing_m = d;
  std::mt19937_64 rng(b.seed);
  t.source_ = mag::sourceLevelField(fine, t.Ny_, t.Nx_, rng);
  t.dipoles_ = mag::drawDipoles(b, (t.ny_ - 1) * d, (t.nx_ - 1) * d, rng);
  auto idx = [](int i, int j, int cols) {
    return static_cast<std::size_t>(i) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(j);
  };

  // The lowest level on the full grid: f and ∂f/∂a, one continuation each.
  const double h0 = plan.front().first + ds;
  std::vector<double> f0 = t.source_, g0 = t.source_;
  mag::applyRadialFilter(f0, t.Ny_, t.Nx_, d, d, [h0](double k) { return std::exp(-k * h0); });
  mag::applyRadialFilter(g0, t.Ny_, t.Nx_, d, d, [h0](double k) { return -k * std::exp(-k * h0); });

  // Scale at base.alt_m over the area's nodes, in synthesizeMap's order:
  // random part to rms (mean removed), plus dipoles, then all to rms.
  double scale = 1.0;
  {
    std::vector<double> other;
    if (b.alt_m != plan.front().first) {
      other = t.source_;
      const double h = b.alt_m + ds;
      mag::applyRadialFilter(other, t.Ny_, t.Nx_, d, d, [h](double k) { return std::exp(-k * h); });
    }
    const std::vector<double>& R = other.empty() ? f0 : other;
    const std::size_t n = static_cast<std::size_t>(t.ny_) * static_cast<std::size_t>(t.nx_);
    double mean = 0.0;
    for (int i = 0; i < t.ny_; ++i)
      for (int j = 0; j < t.nx_; ++j) mean += R[idx(i, j, t.Nx_)];
    const double c1 = mean / static_cast<double>(n);
    double var = 0.0;
    for (int i = 0; i < t.ny_; ++i)
      for (int j = 0; j < t.nx_; ++j) var += (R[idx(i, j, t.Nx_)] - c1) * (R[idx(i, j, t.Nx_)] - c1);
    const double s1 = b.rms_nT / std::sqrt(var / static_cast<double>(n));
    std::vector<double> v(n);
    mean = 0.0;
    for (int i = 0; i < t.ny_; ++i)
      for (int j = 0; j < t.nx_; ++j) {
        double x = s1 * (R[idx(i, j, t.Nx_)] - c1);
        for (const mag::BuriedDipole& dp : t.dipoles_) x += mag::dipoleField(dp, i * d, j * d, b.alt_m).value_nT;
        v[idx(i, j, t.nx_)] = x;
        mean += x;
      }
    const double c2 = mean / static_cast<double>(n);
    var = 0.0;
    for (double x : v) var += (x - c2) * (x - c2);
    const double s2 = b.rms_nT / std::sqrt(var / static_cast<double>(n));
    scale = s1 * s2;
    for (double& x : t.source_) x *= scale;
    for (mag::BuriedDipole& dp : t.dipoles_) dp.peak_nT *= s2;
    t.offset_nT_ = -s2 * (s1 * c1 + c2);
  }

  // Each level's grid values → B-spline coefficients.
  auto finish = [](Level& L, std::vector<double> f, std::vector<double> g) {
    bsplinePrefilter2d(f, L.ny, L.nx);
    bsplinePrefilter2d(g, L.ny, L.nx);
    L.coef = std::move(f);
    L.coef_dz = std::move(g);
  };
  {
    Level L;
    L.alt_m = plan.front().first;
    L.spacing_m = d;
    L.ny = t.Ny_;
    L.nx = t.Nx_;
    for (double& x : f0) x *= scale;
    for (double& x : g0) x *= scale;
    finish(L, std::move(f0), std::move(g0));
    t.levels_.push_back(std::move(L));
  }
  // The coarser levels: the source low-passed at the level grid's Nyquist
  // wavenumber π/spacing (radially; what lies beyond is weighed by at most
  // e^{-π (a + d_s)/spacing} ≤ e^{-π/coarsen_ratio} at that level, below the
  // B-spline's own error) and sampled every 2^j nodes, then continued on
  // that grid: f and ∂f/∂a cost a grid 4^j times smaller.
  std::vector<double> src;  // the source at coarsening src_j
  int src_j = 0;
  for (std::size_t li = 1; li < plan.size(); ++li) {
    const auto [alt, j] = plan[li];
    if (src.empty() || j > src_j) {
      std::vector<double> cur = src.empty() ? t.source_ : src;
      const int ry = t.Ny_ >> src_j, rx = t.Nx_ >> src_j, step = 1 << (j - src_j);
      const double dc = d * (1 << src_j), kc = c::kPi / (d * (1 << j));
      mag::applyRadialFilter(cur, ry, rx, dc, dc, [kc](double k) { return k < kc ? 1.0 : 0.0; });
      src.assign(static_cast<std::size_t>(ry / step) * static_cast<std::size_t>(rx / step), 0.0);
      for (int p = 0; p < ry / step; ++p)
        for (int q = 0; q < rx / step; ++q) src[idx(p, q, rx / step)] = cur[idx(p * step, q * step, rx)];
      src_j = j;
    }
    Level L;
    L.alt_m = alt;
    L.spacing_m = d * (1 << j);
    L.ny = t.Ny_ >> j;
    L.nx = t.Nx_ >> j;
    const double h = alt + ds, dl = L.spacing_m;
    std::vector<double> f = src, g = src;
    mag::applyRadialFilter(f, L.ny, L.nx, dl, dl, [h](double k) { return std::exp(-k * h); });
    mag::applyRadialFilter(g, L.ny, L.nx, dl, dl, [h](double k) { return -k * std::exp(-k * h); });
    finish(L, std::move(f), std::move(g));
    t.levels_.push_back(std::move(L));
  }
  return t;
}

CrustalSample CrustalTruth::sampleLocal(double north_m, double east_m, double alt_m) const {
  CrustalSample s;
  const double N = o_.base.extent_north_m, E = o_.base.extent_east_m;
  if (!(north_m >= -kTolerance_m && north_m <= N + kTolerance_m && east_m >= -kTolerance_m &&
        east_m <= E + kTolerance_m && alt_m >= o_.alt_min_m - kTolerance_m && alt_m <= o_.alt_max_m + kTolerance_m)) {
    return s;  // off the area, outside the span, or NaN
  }
  const double n = std::clamp(north_m, 0.0, N), e = std::clamp(east_m, 0.0, E);
  const double a = std::clamp(alt_m, o_.alt_min_m, o_.alt_max_m);
  if (levels_.size() == 1) {
    const LevelValue L = evalLevel(levels_[0], n, e);
    s.value_nT = L.f;
    s.dN_nT_per_m = L.fN;
    s.dE_nT_per_m = L.fE;
    s.dU_nT_per_m = L.g;
  } else {
    std::size_t i = 0;
    while (i + 2 < levels_.size() && a > levels_[i + 1].alt_m) ++i;
    const Level &L0 = levels_[i], &L1 = levels_[i + 1];
    const LevelValue v0 = evalLevel(L0, n, e), v1 = evalLevel(L1, n, e);
    // Cubic Hermite in altitude on [a0, a1] from the values and vertical
    // derivatives at both ends.
    const double H = L1.alt_m - L0.alt_m, t = (a - L0.alt_m) / H, u = 1.0 - t;
    const double h00 = (1.0 + 2.0 * t) * u * u, h10 = t * u * u, h01 = t * t * (3.0 - 2.0 * t), h11 = -t * t * u;
    const double d00 = 6.0 * t * (t - 1.0), d10 = (3.0 * t - 1.0) * (t - 1.0), d01 = -d00, d11 = t * (3.0 * t - 2.0);
    s.value_nT = h00 * v0.f + h10 * H * v0.g + h01 * v1.f + h11 * H * v1.g;
    s.dN_nT_per_m = h00 * v0.fN + h10 * H * v0.gN + h01 * v1.fN + h11 * H * v1.gN;
    s.dE_nT_per_m = h00 * v0.fE + h10 * H * v0.gE + h01 * v1.fE + h11 * H * v1.gE;
    s.dU_nT_per_m = (d00 * v0.f + d10 * H * v0.g + d01 * v1.f + d11 * H * v1.g) / H;
  }
  s.value_nT += offset_nT_;
  for (const mag::BuriedDipole& dp : dipoles_) {
    const mag::DipoleFieldSample q = mag::dipoleField(dp, n, e, a);
    s.value_nT += q.value_nT;
    s.dN_nT_per_m += q.dN_nT_per_m;
    s.dE_nT_per_m += q.dE_nT_per_m;
    s.dU_nT_per_m += q.dU_nT_per_m;
  }
  s.valid = true;
  return s;
}

CrustalSample CrustalTruth::sample(double lat_rad, double lon_rad, double alt_m) const {
  return sampleLocal(northOf(lat_rad), eastOf(lon_rad), alt_m);
}

double CrustalTruth::at(double lat_rad, double lon_rad, double alt_m) const {
  return sample(lat_rad, lon_rad, alt_m).value_nT;
}

std::size_t CrustalTruth::memoryBytes() const {
  std::size_t n = source_.size();
  for (const Level& L : levels_) n += L.coef.size() + L.coef_dz.size();
  return n * sizeof(double) + levels_.size() * sizeof(Level) + dipoles_.size() * sizeof(mag::BuriedDipole);
}

Result<mag::Map> CrustalTruth::referenceMap(double alt_m, int refine) const {
  const double d = o_.spacing_m, h = alt_m + o_.base.source_depth_m;
  if (refine != 1 && refine != 2)
    return Error{"crustal truth reference: refine must be 1 or 2, is " + std::to_string(refine)};
  if (!(h >= 10.0 * d) || !(alt_m <= 1e5)) {
    return Error{"crustal truth reference: alt_m " + num(alt_m) + " m must be ≥ 10 spacings above the source level"};
  }
  if (refine == 2 && !(c::kPi * h / d >= 30.0)) {
    return Error{"crustal truth reference: refine 2 needs alt_m + source depth ≥ 30 spacing_m / π, alt_m is " +
                 num(alt_m) + " m"};
  }
  const int Ny = Ny_ * refine, Nx = Nx_ * refine;
  std::vector<double> w(static_cast<std::size_t>(Ny) * static_cast<std::size_t>(Nx), 0.0);
  for (int i = 0; i < Ny_; ++i)
    for (int j = 0; j < Nx_; ++j) {
      w[static_cast<std::size_t>(i * refine) * static_cast<std::size_t>(Nx) + static_cast<std::size_t>(j * refine)] =
          source_[static_cast<std::size_t>(i) * static_cast<std::size_t>(Nx_) + static_cast<std::size_t>(j)];
    }
  const double gain = static_cast<double>(refine * refine), dr = d / refine;
  mag::applyRadialFilter(w, Ny, Nx, dr, dr, [h, gain](double k) { return gain * std::exp(-k * h); });
  mag::MapGrid g;
  g.ny = (ny_ - 1) * refine + 1;
  g.nx = (nx_ - 1) * refine + 1;
  g.lat0_rad = lat0_rad_;
  g.lon0_rad = lon0_rad_;
  g.dlat_rad = dr / m_per_rad_lat_;
  g.dlon_rad = dr / m_per_rad_lon_;
  g.alt_m = alt_m;
  g.values_nT.resize(static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(g.nx));
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      double x = w[static_cast<std::size_t>(i) * static_cast<std::size_t>(Nx) + static_cast<std::size_t>(j)] +
                 offset_nT_;
      for (const mag::BuriedDipole& dp : dipoles_) x += mag::dipoleField(dp, i * dr, j * dr, alt_m).value_nT;
      g.values_nT[static_cast<std::size_t>(i) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(j)] = x;
    }
  g.info = "crustal truth reference at " + num(alt_m) + " m, seed " + std::to_string(o_.base.seed);
  return mag::Map::create(std::move(g), "crustal truth reference");
}

}  // namespace magvis::sim
