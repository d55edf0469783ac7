#pragma once
// Tolles-Lawson model of the aircraft's magnetic field (Tolles & Lawson 1950;
// seed chapter eqs. (5)–(9)), in the column layout of MagNav.jl
// `create_TL_A`, so that coefficient vectors are interchangeable with it.
//
// From a vector magnetometer (fluxgate) B = (Bx, By, Bz) [nT, body axes] and a
// total field Bt [nT] (|B| by default, or a scalar magnetometer for the
// "modified" model), with direction cosines ĉ = B/Bt (seed eq. 9) and per-sample
// differences Ḃ (NOT divided by dt — the MagNav.jl convention, so coefficients
// belong to the rate they were fitted at), the columns are, in this order:
//
//   permanent (3)  Bx/Bt, By/Bt, Bz/Bt                                   eq. (6)
//   induced   (6)  ĉx·Bx, ĉx·By, ĉx·Bz, ĉy·By, ĉy·Bz, ĉz·Bz   (÷Bt_scale)  eq. (7)
//             (5)  the same without ĉz·Bz;  (3) ĉx·Bx, ĉy·By, ĉz·Bz
//   eddy      (9)  ĉx·Ḃx, ĉx·Ḃy, ĉx·Ḃz, ĉy·Ḃx, ĉy·Ḃy, ĉy·Ḃz, ĉz·Ḃx, ĉz·Ḃy, ĉz·Ḃz
//                                                           (÷Bt_scale)  eq. (8)
//             (8)  the same without ĉz·Ḃz;  (3) ĉx·Ḃx, ĉy·Ḃy, ĉz·Ḃz
//   fdm       (3)  Ḃx, Ḃy, Ḃz            (fluxgate-derivative terms, unscaled)
//   bias      (1)  1
//
// Bt·ĉi·ĉj = ĉi·Bj is how eq. (7) reads with Bt factored in; Bt_scale
// (50000 nT) keeps the induced and eddy columns of order one. The aircraft field
// along the Earth field is A·a; the compensated scalar is B_scalar − A·a.
//
// Derivatives: kCentral is MagNav.jl `fdm` (x[i+1]−x[i−1])/2 with one-sided
// differences at the two ends; it needs the next sample, so the streaming
// compensator runs one sample behind. kBackward is x[i]−x[i−1] (MagNav.jl
// `fdm(central=false)`, forward difference at the first sample) and has no
// latency.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/mag/butterworth.hpp"

namespace magvis::mag {

/// Which Tolles-Lawson terms the design matrix holds (MagNav.jl `terms`).
struct TlTerms {
  bool permanent = true;  ///< 3 permanent-field columns
  int induced = 6;        ///< 0, 3, 5 or 6 induced-field columns
  int eddy = 9;           ///< 0, 3, 8 or 9 eddy-current columns
  bool fdm = false;       ///< 3 fluxgate-derivative columns
  bool bias = false;      ///< 1 constant column

  int columns() const;
  bool operator==(const TlTerms& o) const;
};

/// Parses MagNav.jl term names: permanent|p|permanent3|p3, induced|i|induced6|i6,
/// induced5|i5, induced3|i3, eddy|e|eddy9|e9, eddy8|e8, eddy3|e3,
/// fdm|f|d|fdm3|f3|d3, bias|b. The error names the unknown or repeated term.
Result<TlTerms> parseTlTerms(const std::vector<std::string>& names);
/// Canonical names of the selected terms ("permanent", "induced5", …).
std::vector<std::string> tlTermNames(const TlTerms& terms);
/// One name per column, in column order ("Bx_hat", "Bx_hat*By", "Bz_hat*dBy", "dBx", "bias").
std::vector<std::string> tlColumnNames(const TlTerms& terms);

enum class TlDerivative { kCentral, kBackward };
const char* toString(TlDerivative d);
Result<TlDerivative> parseTlDerivative(const std::string& name);

struct TlModel {
  TlTerms terms;                                     ///< columns of A
  double bt_scale_nT = 50000.0;                      ///< induced/eddy scale [nT]
  TlDerivative derivative = TlDerivative::kCentral;  ///< fluxgate difference scheme
};

constexpr int kTlMaxColumns = 3 + 6 + 9 + 3 + 1;
/// One row of A, stored without heap allocation.
using TlRow = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kTlMaxColumns, 1>;

/// Row of A for one sample: fluxgate b [nT], total field bt [nT], per-sample
/// fluxgate difference b_dot [nT]. `row` must have terms.columns() entries.
void tlRow(const Vec3& b, double bt, const Vec3& b_dot, const TlModel& model, TlRow& row);

/// Per-sample differences of x under the scheme (length n ≥ 2; n = 1 gives 0).
VecX tlDifference(const VecX& x, TlDerivative scheme);

/// The N×columns design matrix. `bt` empty: Bt = |B| of the fluxgate; otherwise
/// it must have the fluxgate's length (modified Tolles-Lawson with a scalar
/// magnetometer). Inputs must be finite (fitTollesLawson checks that).
MatX tlDesignMatrix(const VecX& bx, const VecX& by, const VecX& bz, const VecX& bt, const TlModel& model);

/// Ridge regression c = argmin |y − A c|² + λ|c|², i.e. (AᵀA + λI) c = Aᵀy,
/// solved without forming AᵀA or an inverse: Householder QR A = QR, then a
/// column-pivoted QR of the small stack [R; √λ I] against [Qᵀy; 0]. Optionally
/// returns the singular values of A (those of R), largest first.
VecX ridgeSolve(const MatX& A, const VecX& y, double lambda, VecX* singular_values = nullptr);

/// Singular values of A (n ≥ m), largest first.
VecX singularValues(const MatX& A);
/// 2-norm condition number σmax/σmin of A (∞ when rank deficient).
double conditionNumber(const MatX& A);

/// Directions of A that no manoeuvre can excite: with the full induced (or
/// induced3) set, Σ ĉi·Bi = Bt is nearly constant and vanishes in the band;
/// with the full eddy (or eddy3) set, Σ ĉi·Ḃi = Ḃt does the same. Their
/// coefficients are fixed by the ridge term only; the aircraft field they
/// carry is a near-constant offset, indistinguishable from a scalar bias.
int tlStructuralNullDirections(const TlTerms& terms);

/// y minus its least-squares fit on [1, index] (MagNav.jl `detrend`), or minus
/// its mean when mean_only.
VecX detrend(const VecX& y, bool mean_only = false);

/// Population standard deviation is not used: all std's here are the sample
/// standard deviation (divisor N−1), as MagNav.jl's `std`.
double sampleStd(const VecX& x);

struct TlFitOptions {
  TlModel model;                  ///< terms, Bt_scale, derivative scheme
  BandOptions band;               ///< band-pass before the fit; band.fs_Hz is the data rate
  int trim = 20;                  ///< samples dropped at each end after filtering
  double lambda = 1e-6;           ///< ridge parameter λ [-] on the band-passed A (absolute, as MagNav.jl)
  bool use_scalar_as_bt = false;  ///< modified TL: Bt from the scalar magnetometer
  double max_condition = 1e4;     ///< warn when condition_number_excited exceeds this
};

struct TlFit {
  VecX coef;  ///< a, in column order
  TlModel model;
  BandType band_type = BandType::kBandPass;
  std::size_t samples = 0;         ///< samples in the segment
  std::size_t samples_fitted = 0;  ///< after trimming
  double condition_number = 0.0;   ///< σmax/σmin of the filtered, trimmed A (as MagNav.jl would see it)
  double
      condition_number_excited = 0.0;  ///< σmax/σ over the terms manoeuvres can excite (see tlStructuralNullDirections)
  double residual_std_nT = 0.0;        ///< std(B_f − A_f a) on the fitted samples
  double std_before_nT = 0.0;          ///< std of the band-passed scalar
  double std_after_nT = 0.0;           ///< std of the band-passed compensated scalar
  double improvement_ratio = 0.0;      ///< std_before / std_after
  std::vector<std::string> warnings;
};

/// Calibration fit (MagNav.jl `create_TL_coef`): builds A, band-passes every
/// non-constant column of A and the scalar with the zero-phase Butterworth
/// filter, trims, and solves the ridge problem. Refuses (with the reason and the
/// offending value) mismatched lengths, non-finite samples, segments too short
/// for the filter, trim and column count, and segments without manoeuvres
/// (band-passed direction cosines that do not vary).
Result<TlFit> fitTollesLawson(const VecX& bx, const VecX& by, const VecX& bz, const VecX& scalar,
                              const TlFitOptions& options);

/// Batch aircraft field A·a [nT] for a whole record (same Bt rule as the fit).
VecX tlAircraftField(const VecX& bx, const VecX& by, const VecX& bz, const VecX& scalar, const TlModel& model,
                     bool use_scalar_as_bt, const VecX& coef);

/// One compensated output of the streaming compensator.
struct TlOutput {
  Time t;                       ///< time of the sample this output belongs to
  double scalar_nT = 0.0;       ///< the raw scalar reading
  double aircraft_nT = 0.0;     ///< A·a
  double compensated_nT = 0.0;  ///< scalar − A·a
  bool restarted = false;       ///< first sample after a start or a gap (one-sided difference)
  /// Backward differences at a (re)start: no previous sample, so Ḃ is taken
  /// as 0 although the model has derivative terms (eddy, fdm). The batch fit
  /// used a forward difference there; this output can be nanotesla off and is
  /// not fused by the engine.
  bool derivative_missing = false;
};

/// Streaming Tolles-Lawson compensation, one sample at a time, no allocation
/// after construction. With kCentral the output for sample i is produced when
/// sample i+1 arrives (latency: one sample period) and `flush()` emits the last
/// one; with kBackward every sample is compensated on arrival (latency 0; the
/// first sample after a (re)start uses Ḃ = 0). A gap longer than 1.5 sample
/// periods, or a time reversal, restarts the difference chain (counted); a
/// non-finite sample is refused and counted, and also restarts the chain. The
/// results equal tlAircraftField on the same samples, except the first
/// sample under kBackward.
class TlCompensator {
 public:
  static Result<TlCompensator> create(const TlModel& model, const VecX& coef, Time sample_period,
                                      bool use_scalar_as_bt);

  /// Feeds one sample; returns the output that became available, if any.
  std::optional<TlOutput> push(Time t, const Vec3& flux_nT, double scalar_nT);
  /// Emits the sample still held back by the central difference, if any.
  std::optional<TlOutput> flush();

  std::uint64_t rejectedNonFinite() const { return rejected_non_finite_; }
  std::uint64_t rejectedTimeReversal() const { return rejected_time_reversal_; }
  std::uint64_t restarts() const { return restarts_; }
  Time latency() const { return model_.derivative == TlDerivative::kCentral ? period_ : Time{}; }

 private:
  struct Held {
    Time t;
    Vec3 b = Vec3::Zero();
    double scalar = 0.0;
    bool restarted = false;
  };
  TlCompensator(const TlModel& model, const VecX& coef, Time period, bool use_scalar_as_bt);
  TlOutput emit(const Held& s, const Vec3& b_dot);

  TlModel model_;
  TlRow coef_;
  TlRow row_;
  Time period_;
  bool use_scalar_as_bt_ = false;
  int held_count_ = 0;  ///< samples in the chain: 0, 1 or 2 (prev, cur)
  Held prev_;           ///< sample i−1
  Held cur_;            ///< sample i (awaiting i+1 under kCentral)
  std::uint64_t rejected_non_finite_ = 0;
  std::uint64_t rejected_time_reversal_ = 0;
  std::uint64_t restarts_ = 0;
};

}  // namespace magvis::mag
