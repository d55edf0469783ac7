#pragma once
// Cramér-Rao lower bound of the navigator on a known (simulated) trajectory:
// the covariance recursion of the same error-state model, linearized at the
// TRUTH instead of the estimate, with every measurement accepted (Tichavský,
// Muravchik & Nehorai 1998: for this linear-Gaussian approximation the
// posterior CRLB recursion is the Kalman covariance recursion at truth). The
// filter's own P can be compared with it, and its errors should approach it.
#include <memory>
#include <optional>

#include "magvis/engine/navigator.hpp"
#include "magvis/filter/eskf.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::engine {

class Crlb {
 public:
  Crlb(const NavigatorOptions& o, std::shared_ptr<const mag::MapStack> maps);

  /// The truth at every IMU sample (its specific force drives the model).
  void truth(const TruthSample& t, double dt_s);
  /// A magnetometer measurement at the current truth (H from the map gradient there).
  void magnetometer();
  /// A 3-D position fix of N, E, D covariance `cov_ned_m2` [m²] (H = [I₃ 0 …]).
  void positionFix(const Mat3& cov_ned_m2);
  /// A position fix as the navigator fuses it (Navigator::fix): 3-D when
  /// f.has_height, else horizontal only (N, E; H = [I₂ 0 …], R the top-left
  /// 2×2 of f.cov_ned_m2; its D row and column are not read). Only the
  /// covariance enters: the bound is linearized at the truth.
  void positionFix(const PositionFix& f);
  void baro();

  const filter::StateMat& P() const { return kf_.P(); }
  /// √(P_NN + P_EE): the bound on the horizontal DRMS at this time [m].
  double horizontal() const;

 private:
  void propagate();
  NavigatorOptions o_;
  std::shared_ptr<const mag::MapStack> maps_;
  filter::Eskf kf_;
  ins::PinsonNoise noise_;
  std::optional<Mat3> last_C_n_b_;  // the attitude at the last propagation
  TruthSample truth_;
  Vec3 f_n_sum_ = Vec3::Zero();
  double dt_sum_ = 0.0;
  double map_sigma_nT_ = 0.0;                  // the map error's 1σ here (use_map_sigma: the map's)
  mag::ContinuedErrorTable map_sigma_factor_;  // its attenuation with the height above the map
};

}  // namespace magvis::engine
