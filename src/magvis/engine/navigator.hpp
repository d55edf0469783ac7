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
#include <limits>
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
  /// The magnetometer's error model (docs/mag.md, "The filter in that
  /// world"). The defaults were chosen on scenarios/default.yaml (the survey
  /// map, the base station subtracted) with its clocks on, seeds 1 … 5: DRMS 10.0 m against a
  /// CRLB of 9.3 m, NEES 9.7 (9 degrees of freedom), magnetometer NIS 0.79
  /// over the accepted updates.
  ///
  /// Magnetic bias FOGM 1σ [nT]: what the compensated scalar's offset does
  /// in time besides its level (the temporal variation the base station
  /// leaves, or all of it without one: then 3 … 4 nT).
  double mag_bias_sigma_nT = 2.0;
  double mag_bias_tau_s = 600.0;  ///< [s]
  /// The part of the magnetic bias that follows the attitude: a
  /// compensation's residual is a function of the aircraft's attitude (the
  /// in-flight fit's heading error, ±1 nT between northbound and southbound
  /// lines in the default scenario; terms outside its model), so it changes
  /// when the aircraft turns and not on a straight line. Its variance grows
  /// by σ² · θ/π for a rotation θ of the attitude between two propagations
  /// (a random walk in the angle turned: σ per half turn). 0: off. Without
  /// it (and a 4 nT bias to follow the turns) the default scenario gave
  /// DRMS 13.3 m, NIS 0.40 over the accepted updates.
  double mag_bias_attitude_sigma_nT = 2.5;
  /// Scalar measurement 1σ [nT]: what is white from sample to sample, the
  /// compensated sensor (0.05 nT of noise and the fluxgate's through the
  /// compensation). The map's curvature over the position σ enters R by the
  /// statistical linearization (mag_linearization) instead of a larger σ
  /// here, and the map's own terms by their models (use_map_sigma). Seeds
  /// 1 … 5 of the default scenario, NIS over all / the accepted updates:
  /// 1.38 / 0.98 at 0.05 nT, 1.18 / 0.81 at 0.06, 1.04 / 0.70 at 0.07 (NEES
  /// 10.1 at each).
  double mag_noise_nT = 0.06;
  /// The map's error where the aircraft is (state kMapError): what the map
  /// does not know of the field along the track (a survey's interpolation
  /// between its lines, levelling residuals, wavelengths shorter than its
  /// cells), a first-order Gauss-Markov process over the distance flown of
  /// 1σ map_error_sigma_nT and correlation length map_error_length_m. The
  /// magnetic bias, a process in time, cannot stand for it: it changes as
  /// fast as the aircraft moves over the map; nor can a white R, as a
  /// correlated error does not average out over the updates. 0: the map is
  /// exact. 0.1 nT over 400 m on the default scenario (seeds 1 … 5): NEES 9.1
  /// against 9.7 without it.
  double map_error_sigma_nT = 0.1;
  /// [m] The survey map of the default scenario: its error's along-track
  /// autocorrelation is 0.78 at 400 m, 0.61 at 800 m, 0.53 at 2 km.
  double map_error_length_m = 1500.0;
  /// use_map_sigma: a map that carries its own 1σ (a survey's grid,
  /// mag/gridding.hpp) gives the map error's 1σ at each point instead of
  /// map_error_sigma_nT, continued to the height read (mag/map_error.hpp: a
  /// map error of correlation length map_error_length_m, attenuated by the
  /// continuation as the field is). Maps without a 1σ keep
  /// map_error_sigma_nT. R is in both cases mag_noise_nT, the field finer than
  /// the map's cells at that height (mag/map_error.hpp UnresolvedPower), the
  /// second-order term of a reading below the map's lowest level
  /// (filter/measurements.hpp) and the statistical linearization's misfit.
  bool use_map_sigma = true;
  /// Scalar updates as an iterated EKF (Gauss-Newton on the map, Bell &
  /// Cathey 1993): the map is re-linearized at the updated position up to
  /// this many times in all (1: the EKF), until the position moves less than
  /// 1 cm. The χ² gate tests the first linearization.
  int mag_update_iterations = 1;
  MagLinearization mag_linearization = MagLinearization::kStatistical;
  /// The map stack's vertical gradient in the scalar measurement's H (the
  /// height column): a height error δh reads the map ∂F/∂z·δh off (0.06 nT/m
  /// × 4 m on the default scenario, as much as the survey map's own error),
  /// and the filter must know it. Off, the magnetometer informs the
  /// horizontal position and the bias only, as in MagNav.jl's filter, and
  /// that error is in no model: seeds 1 … 5 of the default scenario, NEES
  /// 14.4 off against 10.0 on (DRMS 11.6 against 10.1 m).
  bool mag_vertical_gradient = true;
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
  /// A step of the magnetic bias (a load switched on board, a level the
  /// compensation does not know): after this many consecutive scalar updates
  /// refused by the χ² gate (3 … 64; 0: never) whose innovations agree with
  /// a constant (each within 3√R + 5 % of it of their mean), the bias is taken
  /// to have stepped by their mean: its variance grows by the mean's square
  /// and the last reading is fused. Without it a 3 nT step was refused for
  /// up to 70 s: on scenarios/default.yaml with its aircraft terms on
  /// (seeds 1 … 5) DRMS 13.5 m and NIS 7.2, with it (3) 10.3 m and NIS 1.9;
  /// without the load steps it never triggered there (docs/mag.md).
  int mag_step_count = 3;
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

/// Φ and Q_d of the 18-state error model over dt [s], linearized at p: the
/// Pinson 15 (trapezoidal discretization), the two FOGM biases (exact), and
/// the map error, Gauss-Markov over the distance |v_h|·dt flown (exact), of
/// 1σ map_sigma_nT (NaN: o.map_error_sigma_nT).
ins::Discrete<filter::st::kDim> errorStateDiscrete(const ins::PinsonPoint& p, const ins::PinsonNoise& n,
                                                   const NavigatorOptions& o, double dt_s,
                                                   double map_sigma_nT = std::numeric_limits<double>::quiet_NaN());

/// The magnetic bias variance the attitude's change from C_prev to C_now
/// adds (NavigatorOptions::mag_bias_attitude_sigma_nT) [nT²]. Shared by the
/// navigator and its bound (Crlb).
double attitudeBiasVariance(const NavigatorOptions& o, const Mat3& C_prev, const Mat3& C_now);

/// The map error's 1σ at a reading: the map's own 1σ there (map_sigma_nT
/// finite, NavigatorOptions::use_map_sigma) times g, the factor by which the
/// continuation to the height read attenuates it (mag/map_error.hpp
/// ContinuedErrorTable at the height above the map), or else
/// map_error_sigma_nT; and with it, in quadrature, the continuation's own 1σ
/// at that height (mag/map_stack.hpp MapStack::errorAt). Shared
/// by the navigator and its bound (Crlb).
double mapErrorSigma(const NavigatorOptions& o, const mag::ContinuedErrorTable& g, double map_sigma_nT,
                     double dz_above_map_m, double continuation_nT);
/// That table for a stack's heights above its map (empty without a stack).
mag::ContinuedErrorTable continuedErrorTable(const NavigatorOptions& o, const mag::MapStack* maps);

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
  /// The map error's estimate where the aircraft is [nT] (state kMapError).
  double mapError() const { return b_map_ + (openLoop() ? kf_.x()[filter::st::kMapError.idx] : 0.0); }
  double baroBias() const { return b_baro_ + (openLoop() ? kf_.x()[filter::st::kBaroBias.idx] : 0.0); }
  /// The anomaly the magnetometer sees per the last update (z), and the map at p̂.
  double lastAnomaly() const { return last_anomaly_; }
  bool lastOffMap() const { return last_off_map_; }
  /// The last position fix was fused by a re-acquisition (fix_reacquire_count).
  bool lastReacquired() const { return last_reacquired_; }
  /// Bias steps taken by the scalar updates (mag_step_count).
  std::uint64_t magSteps() const { return mag_steps_; }

 private:
  /// The iterated scalar update (mag_update_iterations > 1): false when the
  /// first linearization fails the gate; otherwise m holds the last H and the
  /// innovation for the final EKF step.
  bool iterateScalarMag(double anomaly_nT, const geo::Lla& p, double dt, filter::Measurement<1>& m);
  void propagate();
  /// P and the bias estimates over dt, the error model linearized at p (closed and open loop alike).
  void predictErrors(const ins::PinsonPoint& p, double dt);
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
  double b_mag_ = 0.0, b_baro_ = 0.0, b_map_ = 0.0;
  double map_sigma_nT_ = 0.0;                  // the map error's 1σ here (use_map_sigma: the map's)
  mag::ContinuedErrorTable map_sigma_factor_;  // its attenuation with the height above the map
  double mag_level_ = 0.0;                     // the constant part of the magnetic bias (setMagBias)
  Vec3 f_n_sum_ = Vec3::Zero();
  double dt_sum_ = 0.0;
  double last_anomaly_ = 0.0;
  bool last_off_map_ = false;
  std::optional<ImuSample> last_imu_;     // closed loop: the last integrated sample
  std::optional<Mat3> last_C_n_b_;        // the attitude at the last propagation
  std::optional<InsSolutionSample> ext_;  // open loop: the last external INS sample
  ins::NavState corrected_;               // open loop: ext_ corrected by x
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
  // The consecutive scalar innovations refused by the gate (mag_step_count).
  static constexpr int kMaxGatedMag = 64;
  std::array<double, kMaxGatedMag> gated_mag_{};
  int n_gated_mag_ = 0;
  bool last_reacquired_ = false;
  std::uint64_t mag_steps_ = 0;
  /// After a scalar update refused by the gate: records it, and takes a bias
  /// step (mag_step_count) if the last ones agree. Returns the update's report.
  filter::UpdateReport magStep(const filter::Measurement<1>& m, const filter::UpdateReport& refused);
};

}  // namespace magvis::engine
