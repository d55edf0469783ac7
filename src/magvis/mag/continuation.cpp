#include "magvis/mag/continuation.hpp"

#include <fftw3.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "magvis/core/constants.hpp"
#include "magvis/core/huge_pages.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::mag {

std::vector<double> angularFftFreq(int n, double d) {
  std::vector<double> k(static_cast<std::size_t>(n));
  const double s = 2.0 * constants::kPi / (n * d);
  for (int i = 0; i < n; ++i) k[static_cast<std::size_t>(i)] = s * (i < (n + 1) / 2 ? i : i - n);
  return k;
}

int nextSevenSmooth(int n) {
  for (int m = std::max(n, 1);; ++m) {
    int r = m;
    for (int p : {2, 3, 5, 7})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

namespace {

struct FftwFree {
  void operator()(void* p) const { fftw_free(p); }
};

// FFTW's planner is not reentrant, and the thread count of new plans is a
// global setting: every plan made here is made under this lock.
std::mutex& plannerMutex() {
  static std::mutex m;
  return m;
}

// fftw_init_threads once; false if the threads library cannot start (plans
// are then single-threaded). The planner is also made thread-safe for FFTW
// users elsewhere in the program.
bool fftwThreadsReady() {
  static const bool ok = [] {
    if (fftw_init_threads() == 0) return false;
    fftw_make_planner_thread_safe();
    return true;
  }();
  return ok;
}

// Runs f(begin, end) over [0, n) split into `threads` contiguous blocks, the
// first on the calling thread.
template <typename F>
void parallelBlocks(int n, int threads, const F& f) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    f(0, n);
    return;
  }
  const int block = (n + threads - 1) / threads;
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) {
    const int b = t * block, e = std::min(n, b + block);
    if (b < e) pool.emplace_back([&f, b, e] { f(b, e); });
  }
  f(0, std::min(n, block));
  for (auto& th : pool) th.join();
}

// Periodic linear-ramp expansion of an ny×nx grid into Ny×Nx: the original at
// the top-left, the gap on each axis a straight line from the last sample back
// to the first, so that the periodic extension is continuous.
std::vector<double> rampExpand(const std::vector<double>& v, int ny, int nx, int Ny, int Nx) {
  std::vector<double> out(static_cast<std::size_t>(Ny) * static_cast<std::size_t>(Nx));
  auto O = [&](int i, int j) -> double& {
    return out[static_cast<std::size_t>(i) * static_cast<std::size_t>(Nx) + static_cast<std::size_t>(j)];
  };
  const int gx = Nx - nx, gy = Ny - ny;
  for (int i = 0; i < ny; ++i) {
    for (int j = 0; j < nx; ++j) O(i, j) = v[static_cast<std::size_t>(i * nx + j)];
    const double a = O(i, nx - 1), b = O(i, 0);
    for (int q = 1; q <= gx; ++q) O(i, nx - 1 + q) = a + (b - a) * q / (gx + 1);
  }
  for (int j = 0; j < Nx; ++j) {
    const double a = O(ny - 1, j), b = O(0, j);
    for (int q = 1; q <= gy; ++q) O(ny - 1 + q, j) = a + (b - a) * q / (gy + 1);
  }
  return out;
}

}  // namespace

void applyRadialFilter(std::vector<double>& v, int Ny, int Nx, double dx, double dy,
                       const std::function<double(double)>& H) {
  const int Nh = Nx / 2 + 1;
  const std::size_t nreal = static_cast<std::size_t>(Ny) * static_cast<std::size_t>(Nx);
  const std::size_t ncplx = static_cast<std::size_t>(Ny) * static_cast<std::size_t>(Nh);
  std::unique_ptr<double, FftwFree> buf(static_cast<double*>(fftw_malloc(sizeof(double) * nreal)));
  std::unique_ptr<fftw_complex, FftwFree> spec(static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * ncplx)));
  // Plans are made before the data is copied in (planning may overwrite the arrays).
  fftw_plan fwd = nullptr, inv = nullptr;
  {
    const std::lock_guard<std::mutex> lock(plannerMutex());
    fwd = fftw_plan_dft_r2c_2d(Ny, Nx, buf.get(), spec.get(), FFTW_ESTIMATE);
    inv = fftw_plan_dft_c2r_2d(Ny, Nx, spec.get(), buf.get(), FFTW_ESTIMATE);
  }
  std::copy(v.begin(), v.end(), buf.get());
  fftw_execute(fwd);
  const std::vector<double> kx = angularFftFreq(Nx, dx), ky = angularFftFreq(Ny, dy);
  const double norm = 1.0 / static_cast<double>(nreal);
  for (int i = 0; i < Ny; ++i) {
    for (int j = 0; j < Nh; ++j) {
      const double h = H(std::hypot(kx[static_cast<std::size_t>(j)], ky[static_cast<std::size_t>(i)])) * norm;
      fftw_complex&
          c = spec.get()[static_cast<std::size_t>(i) * static_cast<std::size_t>(Nh) + static_cast<std::size_t>(j)];
      c[0] *= h;
      c[1] *= h;
    }
  }
  fftw_execute(inv);
  fftw_destroy_plan(fwd);
  fftw_destroy_plan(inv);
  std::copy(buf.get(), buf.get() + nreal, v.begin());
}

Result<RadialSpectrum> radialSpectrum(const std::vector<double>& values, int ny, int nx, double dx, double dy) {
  if (ny < 4 || nx < 4 || values.size() != static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx))
    return Error{"spectrum: grid of " + std::to_string(values.size()) + " values is not ny×nx = " + std::to_string(ny) +
                 "×" + std::to_string(nx) + " with ny, nx ≥ 4"};
  if (!(dx > 0.0) || !(dy > 0.0)) return Error{"spectrum: grid spacing must be positive"};
  double mean = 0.0;
  for (double x : values) {
    if (!std::isfinite(x)) return Error{"spectrum: grid has non-finite values"};
    mean += x / static_cast<double>(values.size());
  }
  const int nh = nx / 2 + 1;
  const std::size_t nreal = values.size(), ncplx = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nh);
  std::unique_ptr<double, FftwFree> buf(static_cast<double*>(fftw_malloc(sizeof(double) * nreal)));
  std::unique_ptr<fftw_complex, FftwFree> spec(static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * ncplx)));
  fftw_plan fwd = nullptr;
  {
    const std::lock_guard<std::mutex> lock(plannerMutex());
    fwd = fftw_plan_dft_r2c_2d(ny, nx, buf.get(), spec.get(), FFTW_ESTIMATE);
  }
  auto hann = [](int i, int n) { return 0.5 - 0.5 * std::cos(2.0 * constants::kPi * (i + 0.5) / n); };
  double w2 = 0.0;
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const double w = hann(i, ny) * hann(j, nx);
      const std::size_t c = static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j);
      buf.get()[c] = (values[c] - mean) * w;
      w2 += w * w;
    }
  fftw_execute(fwd);
  fftw_destroy_plan(fwd);
  const std::vector<double> kx = angularFftFreq(nx, dx), ky = angularFftFreq(ny, dy);
  const double dkx = 2.0 * constants::kPi / (nx * dx), dky = 2.0 * constants::kPi / (ny * dy);
  // Parseval: Σ|f w|² = Σ_k |F_k|² / N, and the variance is Σ|f w|² / Σw².
  const double norm = 1.0 / (static_cast<double>(nreal) * w2 * dkx * dky);
  RadialSpectrum r;
  r.nyquist_rad_m = constants::kPi / std::max(dx, dy);
  const double dk = std::max(dkx, dky);
  const auto bins = static_cast<std::size_t>(std::floor(r.nyquist_rad_m / dk));
  std::vector<double> sum(bins, 0.0);
  r.count.assign(bins, 0);
  // The half plane of the real transform holds each |k| once or twice, as the full plane does.
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nh; ++j) {
      const auto b = static_cast<std::size_t>(
          std::hypot(kx[static_cast<std::size_t>(j)], ky[static_cast<std::size_t>(i)]) / dk);
      if (b >= bins) continue;
      const fftw_complex&
          c = spec.get()[static_cast<std::size_t>(i) * static_cast<std::size_t>(nh) + static_cast<std::size_t>(j)];
      sum[b] += (c[0] * c[0] + c[1] * c[1]) * norm;
      ++r.count[b];
    }
  for (std::size_t b = 0; b < bins; ++b) {
    r.k_rad_m.push_back((static_cast<double>(b) + 0.5) * dk);
    r.density_nT2_m2.push_back(r.count[b] > 0 ? sum[b] / r.count[b] : 0.0);
  }
  return r;
}

Result<std::vector<double>> continueGrid(const std::vector<double>& values, int ny, int nx, double dx, double dy,
                                         double dz, const ContinuationOptions& o) {
  if (ny < 2 || nx < 2 || values.size() != static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx)) {
    return Error{"continuation: grid of " + std::to_string(values.size()) +
                 " values is not ny×nx = " + std::to_string(ny) + "×" + std::to_string(nx)};
  }
  if (!(dx > 0.0) || !(dy > 0.0)) return Error{"continuation: grid spacing must be positive"};
  if (dz < 0.0 && !(o.alpha_m2 > 0.0)) {
    return Error{"continuation: downward continuation (dz = " + std::to_string(dz) +
                 " m) needs a Tikhonov regularization alpha > 0"};
  }
  for (double x : values)
    if (!std::isfinite(x)) return Error{"continuation: grid has non-finite values"};

  auto checked = checkedPaddedSize(ny, nx, dx, dy, dz, o);
  if (!checked) return checked.error();
  const PaddedSize padded = *checked;
  const int Ny = padded.ny, Nx = padded.nx;
  std::vector<double> work = o.pad ? rampExpand(values, ny, nx, Ny, Nx) : values;

  applyRadialFilter(work, Ny, Nx, dx, dy, [&](double k) {
    const double e = std::exp(-k * dz);
    return (dz >= 0.0 ? e : e / (1.0 + o.alpha_m2 * k * k * e)) * (o.vertical_derivative ? -k : 1.0);
  });

  std::vector<double> out(values.size());
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j)
      out[static_cast<std::size_t>(i * nx + j)] = work[static_cast<std::size_t>(i) * static_cast<std::size_t>(Nx) +
                                                       static_cast<std::size_t>(j)];
  return out;
}

namespace {
// The |Δz| the padding is made for: a vertical derivative at least 2 cells.
double padDistance(double dx, double dy, double dz, const ContinuationOptions& o) {
  return o.vertical_derivative ? std::max(std::abs(dz), 2.0 * std::max(dx, dy)) : std::abs(dz);
}
}  // namespace

Result<PaddedSize> checkedPaddedSize(int ny, int nx, double dx, double dy, double dz, const ContinuationOptions& o) {
  char b[320];
  if (!(std::abs(dz) <= kMaxContinuationDz_m)) {
    std::snprintf(b, sizeof b, "continuation: dz = %g m is beyond the ±%g m continuation takes", dz,
                  kMaxContinuationDz_m);
    return Error{b};
  }
  if (!(dx > 0.0) || !(dy > 0.0) || !std::isfinite(dx) || !std::isfinite(dy))
    return Error{"continuation: grid spacing must be positive"};
  if (!(o.pad_factor >= 0.0 && std::isfinite(o.pad_factor))) {
    std::snprintf(b, sizeof b, "continuation: pad_factor = %g: expected finite and >= 0", o.pad_factor);
    return Error{b};
  }
  if (!o.pad) return PaddedSize{ny, nx};
  // In floating point first: the padding is pad_factor·|dz|/spacing cells a side.
  const double pz = padDistance(dx, dy, dz, o);
  const double py = std::ceil(o.pad_factor * pz / dy), px = std::ceil(o.pad_factor * pz / dx);
  const double fny = ny + 2.0 * py, fnx = nx + 2.0 * px;
  if (!(fny * fnx <= kMaxContinuationCells)) {
    std::snprintf(b, sizeof b,
                  "continuation: dz = %g m pads the %d x %d grid by %.6g x %.6g cells a side to %.6g x %.6g = %.3g "
                  "cells (%.3g GB); at most %.3g cells are transformed",
                  dz, ny, nx, py, px, fny, fnx, fny * fnx, fny * fnx * 8e-9, kMaxContinuationCells);
    return Error{b};
  }
  return paddedSize(ny, nx, dx, dy, dz, o);
}

PaddedSize paddedSize(int ny, int nx, double dx, double dy, double dz, const ContinuationOptions& o) {
  if (!o.pad) return {ny, nx};
  const double pz = padDistance(dx, dy, dz, o);
  const int px = static_cast<int>(std::ceil(o.pad_factor * pz / dx));
  const int py = static_cast<int>(std::ceil(o.pad_factor * pz / dy));
  return {nextSevenSmooth(ny + 2 * py), nextSevenSmooth(nx + 2 * px)};
}

int continuationThreads(std::size_t fft_cells) {
  if (fft_cells < std::size_t{512} * 512) return 1;
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw, 1u, 8u));
}

// ---------------------------------------------------------------------------
// ContinuationWorkspace

Result<ContinuationWorkspace> ContinuationWorkspace::create(int ny, int nx, double dx, double dy, double dz,
                                                            const ContinuationOptions& o) {
  if (ny < 2 || nx < 2) {
    return Error{"continuation: grid of ny×nx = " + std::to_string(ny) + "×" + std::to_string(nx) +
                 " is too small (at least 2×2)"};
  }
  if (!(dx > 0.0) || !(dy > 0.0)) return Error{"continuation: grid spacing must be positive"};
  if (!std::isfinite(dz)) return Error{"continuation: dz is not finite"};
  if (dz < 0.0 && !(o.alpha_m2 > 0.0)) {
    return Error{"continuation: downward continuation (dz = " + std::to_string(dz) +
                 " m) needs a Tikhonov regularization alpha > 0"};
  }
  auto checked = checkedPaddedSize(ny, nx, dx, dy, dz, o);
  if (!checked) return checked.error();
  ContinuationWorkspace w;
  w.ny_ = ny;
  w.nx_ = nx;
  const PaddedSize p = *checked;
  w.Ny_ = p.ny;
  w.Nx_ = p.nx;
  w.dx_ = dx;
  w.dy_ = dy;
  w.dz_ = dz;
  w.alpha_ = o.alpha_m2;
  w.derivative_ = o.vertical_derivative;
  const std::size_t cells = static_cast<std::size_t>(w.Ny_) * static_cast<std::size_t>(w.Nx_);
  w.threads_ = o.threads > 0 ? o.threads : continuationThreads(cells);
  // Aligned for FFTW's SIMD; a large buffer to whole 2 MiB pages, with huge
  // pages asked for before it is first written.
  const std::size_t align = w.bufferBytes() >= core::kHugePageBytes ? core::kHugePageBytes : 64;
  const std::size_t bytes = (w.bufferBytes() + align - 1) & ~(align - 1);
  w.data_ = static_cast<double*>(std::aligned_alloc(align, bytes));
  if (w.data_) core::adviseHugePages(w.data_, bytes);
  if (!w.data_) {
    return Error{"continuation: cannot allocate the " + std::to_string(w.bufferBytes() >> 20) + " MiB FFT buffer"};
  }
  auto* spec = reinterpret_cast<fftw_complex*>(w.data_);
  {
    const std::lock_guard<std::mutex> lock(plannerMutex());
    const bool threaded = w.threads_ > 1 && fftwThreadsReady();
    if (threaded) fftw_plan_with_nthreads(w.threads_);
    w.fwd_ = fftw_plan_dft_r2c_2d(w.Ny_, w.Nx_, w.data_, spec, FFTW_ESTIMATE);
    w.inv_ = fftw_plan_dft_c2r_2d(w.Ny_, w.Nx_, spec, w.data_, FFTW_ESTIMATE);
    if (threaded) fftw_plan_with_nthreads(1);
    if (!threaded) w.threads_ = 1;
  }
  if (!w.fwd_ || !w.inv_) return Error{"continuation: FFTW could not plan the transforms"};
  return w;
}

ContinuationWorkspace::ContinuationWorkspace(ContinuationWorkspace&& o) noexcept { *this = std::move(o); }

ContinuationWorkspace& ContinuationWorkspace::operator=(ContinuationWorkspace&& o) noexcept {
  if (this != &o) {
    release();
    ny_ = o.ny_;
    nx_ = o.nx_;
    Ny_ = o.Ny_;
    Nx_ = o.Nx_;
    threads_ = o.threads_;
    dx_ = o.dx_;
    dy_ = o.dy_;
    dz_ = o.dz_;
    alpha_ = o.alpha_;
    derivative_ = o.derivative_;
    data_ = std::exchange(o.data_, nullptr);
    fwd_ = std::exchange(o.fwd_, nullptr);
    inv_ = std::exchange(o.inv_, nullptr);
  }
  return *this;
}

ContinuationWorkspace::~ContinuationWorkspace() { release(); }

void ContinuationWorkspace::release() noexcept {
  if (fwd_ || inv_) {
    const std::lock_guard<std::mutex> lock(plannerMutex());  // fftw_destroy_plan is a planner call
    if (fwd_) fftw_destroy_plan(fwd_);
    if (inv_) fftw_destroy_plan(inv_);
    fwd_ = inv_ = nullptr;
  }
  std::free(data_);
  data_ = nullptr;
}

std::size_t ContinuationWorkspace::bufferBytes() const {
  return sizeof(double) * static_cast<std::size_t>(Ny_) * 2 * static_cast<std::size_t>(Nx_ / 2 + 1);
}

Result<void> ContinuationWorkspace::run() {
  if (!data_) return Error{"continuation: run on an empty (moved-from) workspace"};
  const std::size_t ny = static_cast<std::size_t>(ny_), nx = static_cast<std::size_t>(nx_);
  const std::size_t Nh = static_cast<std::size_t>(Nx_ / 2 + 1), S = 2 * Nh;  // row stride of the buffer
  double* d = data_;
  for (std::size_t k = 0; k < ny * nx; ++k) {
    if (!std::isfinite(d[k])) {
      return Error{"continuation: the grid has a non-finite value at row " + std::to_string(k / nx) + ", column " +
                   std::to_string(k % nx) + "; fill it before continuing"};
    }
  }
  // Rows to the buffer's stride, the last first (each row moves to or past
  // where it was, so no row is overwritten before it has moved).
  for (std::size_t i = ny - 1; i >= 1; --i) std::memmove(d + i * S, d + i * nx, nx * sizeof(double));
  // The periodic linear ramp of rampExpand, the same arithmetic.
  const int gx = Nx_ - nx_, gy = Ny_ - ny_;
  if (gx > 0) {
    for (std::size_t i = 0; i < ny; ++i) {
      double* r = d + i * S;
      const double a = r[nx - 1], b = r[0];
      for (int q = 1; q <= gx; ++q) r[nx - 1 + static_cast<std::size_t>(q)] = a + (b - a) * q / (gx + 1);
    }
  }
  const double* last = d + (ny - 1) * S;
  for (int q = 1; q <= gy; ++q) {
    double* r = d + (ny - 1 + static_cast<std::size_t>(q)) * S;
    for (int j = 0; j < Nx_; ++j) r[j] = last[j] + (d[j] - last[j]) * q / (gy + 1);
  }

  fftw_execute(fwd_);
  const std::vector<double> kx = angularFftFreq(Nx_, dx_), ky = angularFftFreq(Ny_, dy_);
  std::vector<double> kx2(Nh);
  for (std::size_t j = 0; j < Nh; ++j) kx2[j] = kx[j] * kx[j];
  const double norm = 1.0 / (static_cast<double>(Ny_) * static_cast<double>(Nx_));
  const double dz = dz_, alpha = alpha_;
  auto* spec = reinterpret_cast<fftw_complex*>(d);
  // Rows i and Ny - i have the same ky², so the same filter: made once, for
  // i = 0 .. Ny/2, and applied to both.
  const int half = Ny_ / 2 + 1;
  parallelBlocks(half, threads_, [&](int i0, int i1) {
    std::vector<double> h(Nh);
    for (int i = i0; i < i1; ++i) {
      const double ky2 = ky[static_cast<std::size_t>(i)] * ky[static_cast<std::size_t>(i)];
      for (std::size_t j = 0; j < Nh; ++j) {
        const double k = std::sqrt(kx2[j] + ky2);
        const double e = std::exp(-k * dz);
        h[j] = (dz >= 0.0 ? e : e / (1.0 + alpha * k * k * e)) * (derivative_ ? -k : 1.0) * norm;
      }
      auto apply = [&](int r) {
        fftw_complex* row = spec + static_cast<std::size_t>(r) * Nh;
        for (std::size_t j = 0; j < Nh; ++j) {
          row[j][0] *= h[j];
          row[j][1] *= h[j];
        }
      };
      apply(i);
      if (i > 0 && Ny_ - i != i) apply(Ny_ - i);
    }
  });
  fftw_execute(inv_);
  // Back to ny·nx contiguous, the first row first.
  for (std::size_t i = 1; i < ny; ++i) std::memmove(d + i * nx, d + i * S, nx * sizeof(double));
  return {};
}

GridSpacing spacingMetres(const MapGrid& g) {
  const double lat_c = g.lat0_rad + 0.5 * (g.ny - 1) * g.dlat_rad;
  return {g.dlon_rad * geo::metresPerRadianLon(lat_c, g.alt_m), g.dlat_rad * geo::metresPerRadianLat(lat_c, g.alt_m)};
}

Result<void> checkContinuable(const MapGrid& g, const double* values) {
  const std::size_t n = static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(g.nx);
  for (std::size_t k = 0; k < n; ++k) {
    if ((!g.mask.empty() && !g.mask[k]) || !std::isfinite(values[k])) {
      return Error{"continuation: the map has masked or NaN cells (first at row " +
                   std::to_string(k / static_cast<std::size_t>(g.nx)) + ", column " +
                   std::to_string(k % static_cast<std::size_t>(g.nx)) + "); fill them before continuing"};
    }
  }
  return {};
}

Result<std::vector<double>> fillHoles(const MapGrid& g, std::vector<std::uint8_t>* valid_out) {
  const std::size_t nx = static_cast<std::size_t>(g.nx), ny = static_cast<std::size_t>(g.ny), n = nx * ny;
  std::vector<double> v(g.values_nT.begin(), g.values_nT.end());
  std::vector<std::uint8_t> known(n, 0);
  bool any = false;
  for (std::size_t k = 0; k < n; ++k) {
    known[k] = (g.mask.empty() || g.mask[k]) && std::isfinite(v[k]) ? 1 : 0;
    any = any || known[k];
  }
  if (!any) return Error{"continuation: the map has no valid cell to fill its holes from"};
  if (valid_out) *valid_out = known;
  std::vector<std::uint8_t> queued(known);
  std::vector<std::size_t> layer, next;
  const auto neighbours = [&](std::size_t k, auto&& f) {
    const std::size_t i = k / nx, j = k % nx;
    if (i > 0) f(k - nx);
    if (i + 1 < ny) f(k + nx);
    if (j > 0) f(k - 1);
    if (j + 1 < nx) f(k + 1);
  };
  for (std::size_t k = 0; k < n; ++k)
    if (known[k])
      neighbours(k, [&](std::size_t q) {
        if (!queued[q]) queued[q] = 1, layer.push_back(q);
      });
  std::vector<double> fill;
  while (!layer.empty()) {
    std::sort(layer.begin(), layer.end());  // the same order whatever the queue's
    fill.assign(layer.size(), 0.0);
    for (std::size_t a = 0; a < layer.size(); ++a) {
      double sum = 0.0;
      int count = 0;
      neighbours(layer[a], [&](std::size_t q) {
        if (known[q]) sum += v[q], ++count;
      });
      fill[a] = sum / count;  // count >= 1: queued from a known neighbour
    }
    next.clear();
    for (std::size_t a = 0; a < layer.size(); ++a) v[layer[a]] = fill[a], known[layer[a]] = 1;
    for (std::size_t k : layer)
      neighbours(k, [&](std::size_t q) {
        if (!queued[q]) queued[q] = 1, next.push_back(q);
      });
    layer.swap(next);
  }
  return v;
}

Result<Map> continueMap(const Map& map, double dz, const ContinuationOptions& o) {
  const MapGrid& g = map.grid();
  std::vector<double> filled;
  std::vector<std::uint8_t> valid;
  const double* values = g.values_nT.data();
  if (auto c = checkContinuable(g, values); !c) {
    if (!o.fill_masked) return c.error();
    auto f = fillHoles(g, &valid);
    if (!f) return f.error();
    filled = std::move(*f);
    values = filled.data();
  }
  auto w = ContinuationWorkspace::create(g.ny, g.nx, map.dxMetres(), map.dyMetres(), dz, o);
  if (!w) return w.error();
  std::copy(values, values + w->size(), w->values());
  if (auto r = w->run(); !r) return r.error();
  MapGrid out = g;
  std::copy(w->values(), w->values() + w->size(), out.values_nT.begin());
  if (!valid.empty()) {  // the holes again: masked, NaN, never a value made up by the fill
    out.mask = std::move(valid);
    for (std::size_t k = 0; k < out.mask.size(); ++k)
      if (!out.mask[k]) out.values_nT[k] = std::numeric_limits<double>::quiet_NaN();
  }
  out.alt_m = g.alt_m + dz;
  return Map::create(std::move(out), "continued map");
}

}  // namespace magvis::mag
