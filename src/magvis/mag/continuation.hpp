#pragma once
// Level-to-level continuation of a potential-field grid in the wavenumber
// domain (seed chapter §2.1.2; Blakely 1995 §12.1): the spectrum is
// multiplied by
//   H(k) = e^{-|k| Δz}                          Δz ≥ 0 (upward)
//   H(k) = e^{-|k| Δz} / (1 + α |k|² e^{-|k| Δz})  Δz < 0 (downward), α > 0
// (Tikhonov-regularized downward continuation), |k| = √(kx² + ky²) with the
// numpy fftfreq convention kx = 2π fftfreq(nx, dx). Transforms by FFTW3
// (real-to-complex and back).
//
// Two implementations of the same computation: continueGrid, the plain
// reference (copies in and out, two FFT arrays, one thread), and
// ContinuationWorkspace, the fast path behind continueMap and
// `magvis map upward` (one FFT buffer transformed in place, FFTW threads, the
// grid loaded into and read back from that buffer). They agree to round-off
// (tests/mag/continuation_test.cpp).
//
// Grids are row-major ny×nx (rows along y/north, columns along x/east),
// spacing dx, dy in metres.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"

struct fftw_plan_s;  // FFTW's plan (fftw3.h: typedef struct fftw_plan_s* fftw_plan)

namespace magvis::mag {

/// 2π · numpy.fft.fftfreq(n, d) [rad/m].
std::vector<double> angularFftFreq(int n, double d);

struct ContinuationOptions {
  bool pad = true;           ///< pad to 7-smooth sizes with a periodic linear ramp
  double pad_factor = 10.0;  ///< padding ≥ pad_factor·|Δz|/spacing cells on each axis
  double alpha_m2 = 0.0;     ///< Tikhonov α [m²] for downward continuation (required > 0 then)
  /// Threads of ContinuationWorkspace (FFTW and the filter): 0 = automatic
  /// (continuationThreads), else this many. continueGrid always uses one.
  int threads = 0;
  /// continueMap on a map with masked or NaN cells (holes): false refuses it;
  /// true fills the holes for the FFT only (fillHoles) and masks the same
  /// cells again in the result, so a hole stays a hole at every height. The
  /// continued values within about pad_factor·|Δz| of a hole carry the fill's
  /// influence (a smooth harmonic-like extension, no step at the edge).
  bool fill_masked = false;
  /// The vertical derivative (up) of the continued field instead of the
  /// field [nT/m]: the filter times −|k| (∂/∂z e^{−|k| z} = −|k| e^{−|k| z}).
  /// Padded at least as for |Δz| = 2 cells, so that a derivative at Δz = 0
  /// does not see the grid's periodic wrap.
  bool vertical_derivative = false;
};

/// The grid's values with its holes (masked or NaN cells) filled, layer by
/// layer inwards from the valid cells, each cell the mean of its already
/// known 4-neighbours (deterministic, O(ny·nx)); `valid` gets 1 per valid
/// cell, 0 per hole. An error if no cell is valid.
Result<std::vector<double>> fillHoles(const MapGrid& grid, std::vector<std::uint8_t>* valid);

/// The radially averaged power spectral density of an ny×nx grid (no NaN),
/// by one FFT of the mean-removed values under a 2-D Hann taper: bin b holds
/// the wavenumbers |k| in [b, b+1)·dk, dk = the coarser axis' 2π/(n·spacing),
/// up to the grid's Nyquist π/max(dx, dy). density_nT2_m2 is the variance per
/// unit of wavenumber area [nT² m²] (Σ density·dkx·dky over the plane = the
/// grid's variance).
struct RadialSpectrum {
  std::vector<double> k_rad_m;         ///< bin centres [rad/m]
  std::vector<double> density_nT2_m2;  ///< mean density in the bin
  std::vector<int> count;              ///< wavenumbers in the bin
  double nyquist_rad_m = 0.0;          ///< π/max(dx, dy)
};
Result<RadialSpectrum> radialSpectrum(const std::vector<double>& values, int ny, int nx, double dx_m, double dy_m);

/// The automatic thread count: 1 for FFT grids below 512² cells (threads cost
/// more than they save there), else the hardware threads, at most 8.
int continuationThreads(std::size_t fft_cells);

/// Continues `values` (ny×nx, no NaN) by dz [m] (up > 0). Without padding the
/// grid is treated as periodic (MagNav.jl `upward_fft` unpadded). The
/// reference implementation (one thread, out-of-place transforms).
Result<std::vector<double>> continueGrid(const std::vector<double>& values, int ny, int nx, double dx_m, double dy_m,
                                         double dz_m, const ContinuationOptions& options = {});

/// The grid spacing continueMap uses: metres east (dx) and north (dy) at the
/// centre latitude and the altitude of the grid (Map::dxMetres, dyMetres).
struct GridSpacing {
  double dx_m = 0.0, dy_m = 0.0;
};
GridSpacing spacingMetres(const MapGrid& grid);

/// continueMap's check of a map's cells: none masked, none non-finite;
/// `values` (ny·nx) stands for grid.values_nT (which may be empty then). The
/// error names the first bad cell.
Result<void> checkContinuable(const MapGrid& grid, const double* values);

/// The same on a Map (by ContinuationWorkspace, options.threads threads):
/// spacing in metres at its centre latitude; the result has alt = map alt +
/// dz. Maps with masked or NaN cells are refused (the FFT needs every cell)
/// unless options.fill_masked.
Result<Map> continueMap(const Map& map, double dz_m, const ContinuationOptions& options = {});

/// An FFT grid size [cells].
struct PaddedSize {
  int ny = 0, nx = 0;
};

/// The largest continuation distance taken: |Δz| ≤ 100 km (the field at
/// 100 km above a survey is the main field's business, not a map's).
constexpr double kMaxContinuationDz_m = 1e5;
/// The largest padded FFT grid: 4e8 cells (a 3.2 GB buffer).
constexpr double kMaxContinuationCells = 4e8;
/// paddedSize after the checks every continuation makes first: dz finite and
/// within ±kMaxContinuationDz_m, pad_factor finite and ≥ 0, spacing > 0, and
/// the padded grid (computed in floating point, so no int can overflow) within
/// kMaxContinuationCells. Errors name dz, the padding and the sizes.
Result<PaddedSize> checkedPaddedSize(int ny, int nx, double dx_m, double dy_m, double dz_m,
                                     const ContinuationOptions& options = {});

/// Padded FFT size of an ny×nx grid continued by dz (what continueGrid and
/// ContinuationWorkspace use): ny×nx unpadded, else each axis grown by
/// ceil(pad_factor·|dz|/spacing) cells a side, rounded up to 7-smooth.
PaddedSize paddedSize(int ny, int nx, double dx_m, double dy_m, double dz_m, const ContinuationOptions& options = {});

/// Continuation of one ny×nx grid in a single FFT buffer of Ny rows by
/// 2(Nx/2+1) doubles (Ny×Nx the padded size, the layout of FFTW's in-place
/// real-to-complex transform): the only large allocation, 1.05 times the grid
/// for a 4096² grid at 100 m continued by 500 m (4200² padded). Load the values (ny·nx,
/// row-major, contiguous) at values(), call run(), read the continued grid
/// back from values(). The result equals continueGrid's to round-off (the
/// same padding, filter and normalization).
///
/// The FFTW plans are made by create() (FFTW_ESTIMATE, so no data is
/// overwritten); planning is serialized inside the library, execution is not
/// (different workspaces may run concurrently).
class ContinuationWorkspace {
 public:
  /// Errors as continueGrid's (sizes, spacing, downward without alpha).
  static Result<ContinuationWorkspace> create(int ny, int nx, double dx_m, double dy_m, double dz_m,
                                              const ContinuationOptions& options = {});
  ContinuationWorkspace(ContinuationWorkspace&& o) noexcept;
  ContinuationWorkspace& operator=(ContinuationWorkspace&& o) noexcept;
  ContinuationWorkspace(const ContinuationWorkspace&) = delete;
  ContinuationWorkspace& operator=(const ContinuationWorkspace&) = delete;
  ~ContinuationWorkspace();

  /// The ny·nx grid values, row-major; contents undefined until loaded.
  double* values() { return data_; }
  const double* values() const { return data_; }
  std::size_t size() const { return static_cast<std::size_t>(ny_) * static_cast<std::size_t>(nx_); }
  int ny() const { return ny_; }
  int nx() const { return nx_; }
  PaddedSize padded() const { return {Ny_, Nx_}; }
  int threads() const { return threads_; }
  /// Bytes of the FFT buffer.
  std::size_t bufferBytes() const;

  /// Continues the loaded values in place (again on a second call: the
  /// values are whatever was loaded or left last). A non-finite value is an
  /// error naming its row and column; the values are left as loaded then.
  Result<void> run();

 private:
  ContinuationWorkspace() = default;
  void release() noexcept;
  int ny_ = 0, nx_ = 0, Ny_ = 0, Nx_ = 0, threads_ = 1;
  double dx_ = 0.0, dy_ = 0.0, dz_ = 0.0, alpha_ = 0.0;
  bool derivative_ = false;
  double* data_ = nullptr;  // Ny_ × 2(Nx_/2+1), std::aligned_alloc'd to 2 MiB
  fftw_plan_s* fwd_ = nullptr;
  fftw_plan_s* inv_ = nullptr;
};

/// Multiplies the spectrum of a real periodic Ny×Nx grid (in place) by the
/// radial filter H(|k|), spacing dx, dy [m]; the inverse transform is
/// normalized, so H ≡ 1 returns the grid unchanged.
void applyRadialFilter(std::vector<double>& grid, int Ny, int Nx, double dx_m, double dy_m,
                       const std::function<double(double)>& H);

/// Smallest n' ≥ n whose prime factors are all ≤ 7.
int nextSevenSmooth(int n);

}  // namespace magvis::mag
