#pragma once
// The engine: every sample goes in through push(), in time order; a solution
// comes out after every IMU sample (ARCHITECTURE.md §1). Simulation, replay
// and live input use this one path.
//
// Each input sample ends in exactly one of: fused, or rejected with a reason
// (non-finite values, time reversal or duplicate, IMU gap, χ² gate, off the
// map, not yet compensated, …), counted per sensor. An IMU gap (an interval
// longer than 1.5 nominal periods, e.g. samples lost or rejected) is not
// filled with data: the INS coasts over the missing time on the last rates
// held, with the covariance grown for what that may miss and the
// coning/sculling history restarted (Navigator::bridge); the sample after it is
// then integrated as usual. Gaps are counted (Accounting::imu_gaps, and the
// seconds bridged) and flagged in the solution's health.
//
// Closed loop (the default) the IMU drives the INS and external INS samples
// are rejected as disabled; open loop (navigator.loop = Loop::kOpen) the
// external INS drives the filter, a solution comes out after each of its
// samples, and IMU samples are rejected as disabled.
//
// Scalar magnetometer: with Tolles-Lawson coefficients set, each scalar sample
// is paired with the vector magnetometer sample of the same time (either may
// come first) and compensated by the streaming compensator (use backward
// differences for no latency); without coefficients the scalar is taken as
// already compensated.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "magvis/engine/navigator.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::engine {

using Sample = std::variant<ImuSample, ScalarMagSample, VectorMagSample, BaroSample, PositionFix, InsSolutionSample>;

enum class Sensor : std::uint8_t { kImu, kScalarMag, kVectorMag, kBaro, kPositionFix, kInsSolution, kCount };
const char* toString(Sensor s);

enum class Outcome : std::uint8_t {
  kFused,
  kNonFinite,
  kTimeReversal,  ///< earlier than, or equal to, the previous sample of the sensor
  kGate,          ///< χ² gate
  kOffMap,
  kNotCompensated,  ///< scalar sample without its vector sample (or before coefficients)
  kDisabled,        ///< the aid is switched off in the options
  kNumerical,       ///< innovation covariance not positive
  kCount
};
const char* toString(Outcome o);

struct Accounting {
  std::array<std::array<std::uint64_t, static_cast<std::size_t>(Outcome::kCount)>,
             static_cast<std::size_t>(Sensor::kCount)>
      counts{};
  std::uint64_t imu_gaps = 0;  ///< IMU gaps bridged (not samples: the time between two samples)
  double imu_gap_s = 0.0;      ///< their total length [s]
  std::uint64_t count(Sensor s, Outcome o) const {
    return counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(o)];
  }
  std::uint64_t total(Sensor s) const;
};

/// Health flags of a solution.
enum HealthFlag : std::uint32_t {
  kHealthImuGap = 1u << 0,      ///< the last IMU interval followed a gap
  kHealthMagTimeout = 1u << 1,  ///< no magnetometer update for mag_timeout_s
  kHealthOffMap = 1u << 2,      ///< the last magnetometer sample was off the map
};

struct Solution {
  Time t;
  ins::NavState state;
  filter::StateVec sigma = filter::StateVec::Zero();
  std::uint32_t health = 0;
  double mag_bias_nT = 0.0;
};

struct EngineOptions {
  NavigatorOptions navigator;
  bool use_mag = true;
  bool use_fixes = true;
  bool use_baro = true;
  double imu_period_s = 0.01;   ///< nominal IMU period [s] (gaps are judged against it)
  double mag_timeout_s = 5.0;   ///< health flag when no magnetometer update for this long [s]
};

class Engine {
 public:
  Engine(const ins::NavState& initial, const EngineOptions& o, std::shared_ptr<const mag::MapStack> maps,
         std::shared_ptr<const mag::MainField> main_field);

  /// Feeds one sample (time order across sensors; IMU first at equal times).
  void push(const Sample& s);
  /// Called after every fused IMU sample.
  void onSolution(std::function<void(const Solution&)> f) { on_solution_ = std::move(f); }
  /// Called after every scalar magnetometer sample that reached the filter
  /// (fused, or rejected by the gate or numerically), with its time and report.
  void onMagUpdate(std::function<void(Time, const filter::UpdateReport&)> f) { on_mag_ = std::move(f); }
  /// Sets (or replaces) the Tolles-Lawson compensation of the scalar magnetometer.
  Result<void> setCompensation(const mag::TlModel& model, const VecX& coef, Time period, bool use_scalar_as_bt);
  /// Seeds the navigator's magnetic bias estimate [nT].
  void setMagBias(double b_nT) { nav_.setMagBias(b_nT); }
  /// Switches aids on or off (e.g. GNSS lost).
  void setAids(bool use_mag, bool use_fixes, bool use_baro);

  const Accounting& accounting() const { return acc_; }
  const Navigator& navigator() const { return nav_; }
  /// The report of the last scalar magnetometer update that reached the filter.
  const filter::UpdateReport& lastMagReport() const { return last_mag_; }

 private:
  void count(Sensor s, Outcome o) { ++acc_.counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(o)]; }
  void imu(const ImuSample& s);
  void scalar(const ScalarMagSample& s);
  void vector(const VectorMagSample& s);
  void baro(const BaroSample& s);
  void fix(const PositionFix& s);
  void externalIns(const InsSolutionSample& s);
  void emitSolution(Time t);
  void pairMag();
  void fuseMag(Time t, double compensated_nT);
  Outcome outcomeOf(const filter::UpdateReport& r) const;
  bool inOrder(Sensor s, Time t);

  EngineOptions o_;
  Navigator nav_;
  std::optional<mag::TlCompensator> tl_;
  std::optional<ScalarMagSample> pending_scalar_;
  std::optional<VectorMagSample> pending_vector_;
  Accounting acc_;
  std::array<std::optional<Time>, static_cast<std::size_t>(Sensor::kCount)> last_t_{};
  std::function<void(const Solution&)> on_solution_;
  std::function<void(Time, const filter::UpdateReport&)> on_mag_;
  filter::UpdateReport last_mag_;
  Time last_mag_update_;
  std::uint32_t health_ = 0;
};

}  // namespace magvis::engine
