#pragma once
// The closed-loop navigator: the strapdown INS on raw IMU increments, with
// the error-state filter (filter/eskf.hpp) aided by the scalar magnetometer
// (map matching), position fixes and the barometer. After every accepted
// update the estimated errors are injected into the INS and the biases and
// reset (ins/error_state.hpp; attitude Ĉ ← exp([ψ×]) Ĉ).
//
// Covariance propagation: by default accumulated between aiding updates — the
// Pinson model is linearized at the current solution with the mean specific
// force since the last propagation and discretized once over the whole
// interval (0.1 s at 10 Hz magnetometer rate, far below the Schuler period, so
// the linearization error is negligible and the cost is independent of the IMU
// rate). kEveryImu propagates at every IMU sample.
//
// Open loop (Loop::kOpen): the navigator follows an external INS solution
// (InsSolutionSample) instead of integrating the IMU. The error state x is
// propagated with the Pinson model linearized at the external INS between its
// samples and updated by the aids, but never fed back: the solution is the
// external INS corrected by x (truth = INS + x, ins/error_state.hpp), and the
// measurement models are evaluated at that corrected solution, with the bias
// estimates seed + x. This is how flights that recorded only an INS output
// (the public SGL data, MagNav.jl's examples) are navigated.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "magvis/core/time.hpp"
#include "magvis/filter/eskf.hpp"
#include "magvis/filter/measurements.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/ins/pinson.hpp"
#include "magvis/ins/strapdown.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::engine {

enum class CovariancePropagation { kAccumulated, kEveryImu };
enum class Loop { kClosed, kOpen };
/// How the scalar measurement is linearized on the map: at the estimate (the
/// EKF's tangent plane) or statistically over the position uncertainty
/// (filter::scalarMagMeasurementStatistical).
enum class MagLinearization { kLocal, kStatistical };

struct NavigatorOptions {
  ins::ImuErrorModel imu = ins::navigation();  ///< IMU grade the filter assumes
  double init_pos_sigma_m = 3.0;               ///< initial position 1σ per axis [m]
  double init_vel_sigma_m_s = 0.05;            ///< [m/s]
  double init_tilt_sigma_rad = 1e-4;           ///< roll/pitch tilt 1σ [rad]
  double init_heading_sigma_rad = 1e-3;        ///< heading 1σ [rad]
  /// Magnetic bias FOGM 1σ [nT]: what the compensated scalar's offset does
  /// besides its level (temporal variation, the compensation's heading
  /// error between lines). 4 nT over 600 s on scenarios/ideal.yaml (3 nT of
  /// temporal FOGM, 10 nT of diurnal, a ±0.9 nT heading error of the
  /// in-flight fit): NIS 0.90 … 0.93 over seeds 1 … 5; on seed 1 (the
  /// vertical gradient still in H) 3 nT gave NIS 1.30 and NEES 12.9, 5 nT
  /// NIS 0.70, 10 nT NIS 0.29 (docs/mag.md).
  double mag_bias_sigma_nT = 4.0;
  double mag_bias_tau_s = 600.0;  ///< [s]
  /// Scalar measurement 1σ [nT]: what is white from sample to sample, the
  /// compensated sensor (0.05 nT of noise and the fluxgate's through the
  /// compensation: ≈ 0.1 nT in the default scenario's innovations). The
  /// map's curvature over the position σ enters R by the statistical
  /// linearization (mag_linearization) instead of a larger σ here; with the
  /// local linearization 0.4 nT was needed (it hid that error).
  double mag_noise_nT = 0.1;
  /// use_map_sigma: a map that carries its own 1σ (a survey's grid,
  /// mag/gridding.hpp) is used by its error model instead of mag_noise_nT:
  ///  - the measurement's R is what is white from sample to sample: the
  ///    compensated sensor (mag_sensor_noise_nT) and the field finer than the
  ///    map resolves (map_unresolved_nT);
  ///  - the map's error, correlated along the track, enters the magnetic
  ///    bias: between two scalar updates a distance Δs apart, P_bb grows by
  ///    σ_map² (1 − e^(−2Δs/L)), σ_map the map's 1σ at the point and L =
  ///    map_error_length_m (the increments of a Gauss-Markov process over
  ///    distance of variance σ_map² and correlation length L).
  /// Off by default: on the survey world (scenarios/survey.yaml, seed 1) it
  /// made the filter less consistent than mag_noise_nT (docs/mag.md), the
  /// map error being small there (0.28 nT along the track) and the
  /// inconsistency the filter's own (a small R is inconsistent on the ideal
  /// world too).
  bool use_map_sigma = false;
  double mag_sensor_noise_nT = 0.1;   ///< [nT]
  double map_unresolved_nT = 0.1;     ///< [nT]
  double map_error_length_m = 400.0;  ///< [m]
  /// Scalar updates as an iterated EKF (Gauss-Newton on the map, Bell &
  /// Cathey 1993): the map is re-linearized at the updated position up to
  /// this many times in all (1: the EKF), until the position moves less than
  /// 1 cm. The χ² gate tests the first linearization.
  int mag_update_iterations = 1;
  MagLinearization mag_linearization = MagLinearization::kStatistical;
  /// The map stack's vertical gradient in the scalar measurement's H (the
  /// height column). Off, the magnetometer informs the horizontal position
  /// and the bias only and the height is the barometer's, as in MagNav.jl's
  /// filter: the map's vertical gradient is a derivative of its shortest
  /// wavelengths (known less well than its values), and a compensation or
  /// temporal error the bias has not followed yet moves the height by it.
  bool mag_vertical_gradient = false;
  double baro_bias_sigma_m = 5.0;   ///< barometer bias FOGM 1σ [m]
  double baro_bias_tau_s = 1800.0;  ///< [s]
  double baro_noise_m = 1.0;        ///< [m]
  double gate_probability = 0.999;  ///< χ² gate (0: none)
  double year = 2026.5;             ///< decimal year for the main field
  bool mag_is_anomaly = false;      ///< the scalar input has the core field removed already
  CovariancePropagation propagation = CovariancePropagation::kAccumulated;
  /// Across an IMU gap the last sample's rates are held (bridge()), and the
  /// covariance grows by what holding them may miss: this acceleration and
  /// angular-rate 1σ over the gap.
  double gap_accel_sigma_m_s2 = 1.0;
  double gap_rate_sigma_rad_s = 0.01;
  /// Re-acquisition: after this many consecutive position fixes of one
  /// source refused by the χ² gate (3 … 16; 0: never), whose innovations
  /// follow a smooth track (a quadratic in time, residuals within 3σ of each
  /// fix + 1 m + 5 % of the innovation), the fixes are taken to agree with
  /// each other and the filter to have lost them: the position covariance
  /// grows by the track's offset (ννᵀ) and the velocity covariance by its
  /// rate, and the last fix is fused. Without it, a filter that left its
  /// fixes' gate (after an outage and a stretch without fixes) refused every
  /// later one.
  int fix_reacquire_count = 5;
  Loop loop = Loop::kClosed;  ///< kOpen: on an external INS solution
};

/// The navigation state an external INS sample describes.
ins::NavState toNavState(const InsSolutionSample& s);

/// The initial covariance the options describe.
filter::StateMat initialCovariance(const NavigatorOptions& o);

/// The filter's INS noise model: white noise from ARW/VRW and FOGM biases from
/// the in-run figures, or (a grade without in-run figures) FOGM with the turn-on
/// σ, so the biases stay observable and P positive.
ins::PinsonNoise filterNoise(const NavigatorOptions& o);

/// Φ and Q_d of the 17-state error model over dt [s], linearized at p: the
/// Pinson 15 (trapezoidal discretization) and the two FOGM biases (exact).
ins::Discrete<filter::st::kDim> errorStateDiscrete(const ins::PinsonPoint& p, const ins::PinsonNoise& n,
                                                   const NavigatorOptions& o, double dt_s);

/// The magnetometer's measurement model at a point of a map with a 1σ
/// (NavigatorOptions::use_map_sigma): R and the bias covariance increment
/// since `last` (none: 0). Shared by the navigator and its bound (Crlb).
struct MapErrorModel {
  double R_nT2 = 0.0;
  double bias_increment_nT2 = 0.0;
};
MapErrorModel mapErrorModel(const NavigatorOptions& o, double map_sigma_nT, const geo::Lla& p,
                            const std::optional<geo::Lla>& last);
/// With o.use_map_sigma and a map 1σ here: R ← the model's R, the bias
/// variance of `kf` grows by the model's increment, and `last` becomes p.
/// Otherwise nothing changes. Returns whether R was replaced.
bool applyMapErrorModel(const NavigatorOptions& o, double map_sigma_nT, const geo::Lla& p,
                        std::optional<geo::Lla>& last, double& R_nT2, filter::Eskf& kf);

class Navigator {
 public:
  Navigator(const ins::NavState& initial, const NavigatorOptions& o, std::shared_ptr<const mag::MapStack> maps,
            std::shared_ptr<const mag::MainField> main_field);

  /// One IMU interval (bias estimates removed, then the strapdown step). Closed loop only.
  void imu(const ImuSample& s);
  /// An IMU gap up to time t: the INS coasts on the last sample's rates held
  /// over the gap (coning/sculling history restarted), and the covariance is
  /// propagated over it with the extra uncertainty of the held rates
  /// (gap_accel_sigma_m_s2, gap_rate_sigma_rad_s). Closed loop only.
  void bridge(Time t);
  /// The external INS at its next sample: the error state is propagated from
  /// the previous sample (linearized there) to this one. Open loop only.
  void externalIns(const InsSolutionSample& s);
  bool openLoop() const { return o_.loop == Loop::kOpen; }
  /// Aiding updates, each evaluated at the aid's own time t (ARCHITECTURE.md
  /// §4): the navigation state is predicted from the last IMU (or external
  /// INS) sample at t_k to t on the held rates (predictedAt), the measurement
  /// model is evaluated there, and its Jacobian is carried back to the error
  /// state at t_k through the error dynamics over dt = t − t_k (δp(t) =
  /// δp(t_k) + δv(t_k)·dt; the other couplings are O(dt²) over a fraction of an
  /// IMU period). The correction is then applied at t_k. An aid stamped at or
  /// before t_k (dt ≤ 0: the tick itself, or a late aid with the history off)
  /// is evaluated at the state of t_k.
  /// A compensated total-field reading stamped t.
  filter::UpdateReport updateScalarMag(Time t, double compensated_nT);
  filter::UpdateReport updatePositionFix(const PositionFix& f);
  filter::UpdateReport updateBaro(const BaroSample& b);
  /// The navigation state predicted to time t ≥ t_k (see above), and dt [s]
  /// (0 when t ≤ t_k: then the state of t_k itself).
  ins::NavState predictedAt(Time t, double* dt_s = nullptr) const;

  /// The solution: the INS (closed loop), or the external INS corrected by x (open loop).
  const ins::NavState& state() const { return openLoop() ? corrected_ : ins_.state(); }
  /// 1σ of every error state [SI].
  filter::StateVec sigma() const;
  const filter::StateMat& P() const { return kf_.P(); }
  /// Sets the magnetic bias estimate (e.g. the compensation level from an
  /// in-flight calibration); its uncertainty stays as it is. The value is a
  /// constant level: the Gauss-Markov part of the bias, which decays towards
  /// it, restarts at 0. (A level of −200 nT decaying with τ = 600 s would
  /// move the prediction by 0.3 nT/s, which the filter could only follow by
  /// moving the position along the map's gradient.)
  void setMagBias(double b_nT) {
    mag_level_ = b_nT;
    b_mag_ = 0.0;
  }
  Vec3 accelBias() const {
    return b_a_ + (openLoop() ? Vec3(kf_.x().segment<3>(filter::st::kAccBias.idx)) : Vec3::Zero());
  }
  Vec3 gyroBias() const {
    return b_g_ + (openLoop() ? Vec3(kf_.x().segment<3>(filter::st::kGyroBias.idx)) : Vec3::Zero());
  }
  double magBias() const { return mag_level_ + b_mag_ + (openLoop() ? kf_.x()[filter::st::kMagBias.idx] : 0.0); }
  double baroBias() const { return b_baro_ + (openLoop() ? kf_.x()[filter::st::kBaroBias.idx] : 0.0); }
  /// The anomaly the magnetometer sees per the last update (z), and the map at p̂.
  double lastAnomaly() const { return last_anomaly_; }
  bool lastOffMap() const { return last_off_map_; }
  /// The last position fix was fused by a re-acquisition (fix_reacquire_count).
  bool lastReacquired() const { return last_reacquired_; }

 private:
  /// The iterated scalar update (mag_update_iterations > 1): false when the
  /// first linearization fails the gate; otherwise m holds the last H and the
  /// innovation for the final EKF step.
  bool iterateScalarMag(double anomaly_nT, const geo::Lla& p, double dt, filter::Measurement<1>& m);
  void propagate();
  void inject();
  /// After an accepted update: inject and reset (closed loop) or correct the external INS (open loop).
  void applyCorrection();
  /// After a fix refused by the gate: records it, and re-acquires (see
  /// fix_reacquire_count) if the last ones agree. Returns the update's report.
  template <int M>
  filter::UpdateReport reacquire(const PositionFix& f, const Vec<M>& innovation, const Mat<M, filter::st::kDim>& H,
                                 const Mat<M, M>& R, const filter::UpdateReport& refused);

  NavigatorOptions o_;
  std::shared_ptr<const mag::MapStack> maps_;
  std::shared_ptr<const mag::MainField> field_;
  ins::Strapdown ins_;
  filter::Eskf kf_;
  ins::PinsonNoise noise_;
  Vec3 b_a_ = Vec3::Zero(), b_g_ = Vec3::Zero();
  double b_mag_ = 0.0, b_baro_ = 0.0;
  double mag_level_ = 0.0;  // the constant part of the magnetic bias (setMagBias)
  Vec3 f_n_sum_ = Vec3::Zero();
  double dt_sum_ = 0.0;
  double last_anomaly_ = 0.0;
  bool last_off_map_ = false;
  std::optional<geo::Lla> last_map_point_;  // where the map error was last accounted for
  std::optional<ImuSample> last_imu_;       // closed loop: the last integrated sample
  std::optional<InsSolutionSample> ext_;    // open loop: the last external INS sample
  ins::NavState corrected_;                 // open loop: ext_ corrected by x
  // The consecutive fixes refused by the gate (oldest first): time, N-E-D
  // innovation, the largest variance of the fix's covariance.
  struct GatedFix {
    double t_s = 0.0;
    Vec3 nu = Vec3::Zero();
    double r_max = 0.0;
    std::uint32_t source = 0;
  };
  static constexpr int kMaxGatedFixes = 16;
  std::array<GatedFix, kMaxGatedFixes> gated_{};
  int n_gated_ = 0;
  bool last_reacquired_ = false;
};

}  // namespace magvis::engine
