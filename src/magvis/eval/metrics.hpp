#pragma once
// Accuracy figures of a navigation run against the truth:
//   DRMS = √(mean |e_h|²) of the horizontal error e_h (2-D RMS), CEP50/CEP95 the
//   50th/95th percentiles of |e_h|, max and final |e_h|;
//   NEES = eᵀ P⁻¹ e (consistency: its time average should lie near the state
//   dimension) and NIS = νᵀ S⁻¹ ν of the measurement updates, each with the
//   two-sided 95 % interval of the mean of N independent χ²(dof) values
//   (Bar-Shalom, Li & Kirubarajan 2001 §5.4; consecutive samples are
//   correlated, so the interval is a guide, not a test).
#include <cstddef>
#include <utility>
#include <vector>

namespace magvis::eval {

/// The p-th percentile (p in [0, 100]) of the values by linear interpolation
/// between order statistics (Hyndman & Fan type 7); NaN when there are none.
double percentile(std::vector<double> values, double p);

class HorizontalErrors {
 public:
  void add(double north_m, double east_m);
  std::size_t count() const { return norms_.size(); }
  double drms() const;
  double cep(double percentile) const;  ///< percentile in (0, 100)
  double max() const;
  double final() const;

 private:
  std::vector<double> norms_;
  double sum2_ = 0.0;
};

/// Running mean of χ² statistics of one dimension.
class ChiSquareMean {
 public:
  explicit ChiSquareMean(int dof) : dof_(dof) {}
  void add(double v) {
    sum_ += v;
    ++n_;
  }
  std::size_t count() const { return n_; }
  int dof() const { return dof_; }
  double mean() const { return n_ ? sum_ / static_cast<double>(n_) : 0.0; }
  /// 95 % interval of the mean of count() independent χ²(dof) values.
  std::pair<double, double> bounds95() const;

 private:
  int dof_;
  double sum_ = 0.0;
  std::size_t n_ = 0;
};

/// The consistency of M Monte Carlo runs (Bar-Shalom, Li & Kirubarajan 2001,
/// §5.4.2): at each epoch the average NEES over the runs (ANEES), whose M·ANEES
/// is χ² with M·dof degrees of freedom for a consistent filter; the two-sided
/// 95 % interval of the ANEES; its mean over the epochs and the fraction of
/// epochs inside the interval. Runs of unequal length are taken over the
/// epochs they share.
struct AneesStatistics {
  double lo = 0.0, hi = 0.0;     ///< the 95 % interval of the ANEES
  double mean = 0.0;             ///< mean over the epochs (NaN: no epoch)
  double fraction_inside = 0.0;  ///< epochs whose ANEES lies inside [lo, hi] (NaN: no epoch)
  std::size_t epochs = 0;        ///< common to all runs
};
AneesStatistics aneesStatistics(const std::vector<const std::vector<double>*>& nees_per_run, double dof);

}  // namespace magvis::eval
