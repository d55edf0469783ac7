#pragma once
// Butterworth IIR filters (band-, low-, high-pass) as cascades of second-order
// sections, and the zero-phase forward-backward filter applied to them.
//
// Design (the classic analog-prototype route, as DSP.jl digitalfilter /
// scipy.signal.butter):
//  1. Analog prototype of order N: poles p_k = exp(iπ(2k+N-1)/(2N)), k = 1..N,
//     no zeros, unit gain (|H(jΩ)|² = 1/(1+Ω^2N)).
//  2. Corners pre-warped, W = 2 fs tan(π f / fs), so that the digital filter
//     has its -3 dB points exactly at the requested frequencies.
//  3. Frequency transformation: low-pass s → s/W; high-pass s → W/s;
//     band-pass s → (s² + W1 W2)/(s (W2 - W1)) (two poles per prototype pole,
//     N zeros at s = 0).
//  4. Bilinear transform z = (2fs + s)/(2fs - s); zeros at s = ∞ map to z = -1;
//     the gain is carried through exactly: k_d = k ∏(2fs - z_i)/∏(2fs - p_i).
//  5. Complex-conjugate poles paired into biquads; band-pass numerators
//     ∝ [1, 0, -1], low-pass [1, 2, 1], high-pass [1, -2, 1]; an odd-order low-
//     or high-pass gets one first-order section (b2 = a2 = 0). The overall gain
//     is folded into the first section.
//
// Zero-phase filtering (as scipy.signal.sosfiltfilt with its default odd
// padding, and DSP.jl filtfilt): the signal is extended at both ends by an odd
// reflection of padLength() samples, filtered forward and then backward, each
// pass starting from the step steady state of the cascade (scipy sosfilt_zi)
// scaled by the first sample of that pass; the padding is then removed. The
// result has magnitude response |H|² and zero phase.
//
// The selection rules for the band type follow MagNav.jl get_bpf.
#include <complex>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "magvis/core/result.hpp"

namespace magvis::mag {

/// One second-order section, a0 = 1:
/// H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct Biquad {
  double b0, b1, b2, a1, a2;
};

enum class BandType { kBandPass, kLowPass, kHighPass, kAllPass };

struct BandOptions {
  double pass1_Hz = 0.1;  ///< lower corner [Hz]; <= 0 or >= fs/2 means "off" (no high-pass part)
  double pass2_Hz = 0.9;  ///< upper corner [Hz]; <= 0 or >= fs/2 means "off" (no low-pass part)
  double fs_Hz = 10.0;    ///< sample rate [Hz]
  int poles = 4;          ///< Butterworth prototype order [-] (a band-pass has 2*poles poles)
};

class ButterworthFilter {
 public:
  /// Both corners on → band-pass; only pass2 on → low-pass at pass2; only
  /// pass1 on → high-pass at pass1; both off → all-pass (no sections).
  /// Errors name the option and its value: fs_Hz <= 0 or not finite,
  /// poles < 1 or > 12, non-finite corners, band-pass with pass1_Hz >= pass2_Hz.
  static Result<ButterworthFilter> design(const BandOptions& o);

  BandType type() const { return type_; }
  const BandOptions& options() const { return options_; }
  /// The cascade; the overall gain is folded into the first section.
  const std::vector<Biquad>& sections() const { return sections_; }

  /// Frequency response H(exp(j 2π f/fs)) [-] at f_Hz [Hz].
  std::complex<double> response(double f_Hz) const;

  /// Samples of odd reflection added at each end by filtfilt:
  /// 3 * (2 * sections().size()), 0 for the all-pass.
  std::size_t padLength() const { return 6 * sections_.size(); }

  /// Zero-phase forward-backward filter of x[0..n) into y[0..n) (y may alias
  /// x). Requires n > padLength() (any n for the all-pass, which copies x).
  Result<void> filtfilt(const double* x, std::size_t n, double* y) const;
  Result<Eigen::VectorXd> filtfilt(const Eigen::VectorXd& x) const;

 private:
  /// Step steady state of one transposed-direct-form-II section [-].
  struct SectionState {
    double z1, z2;
  };

  ButterworthFilter() = default;

  BandType type_ = BandType::kAllPass;
  BandOptions options_;
  std::vector<Biquad> sections_;
  /// Per-section state for a unit step at the cascade input, i.e. including
  /// the DC gain of the preceding sections (scipy sosfilt_zi).
  std::vector<SectionState> step_state_;
};

}  // namespace magvis::mag
