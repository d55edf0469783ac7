#pragma once
// The engine: every sample goes in through push(); a solution comes out after
// every IMU sample (ARCHITECTURE.md §1, §5). Simulation, replay and live input
// use this one path.
//
// Each input sample ends in exactly one of: fused, or rejected with a reason
// (non-finite values, time reversal, duplicate, out of the horizon, IMU gap,
// χ² gate, off the map, not yet compensated, …), or dropped by a buffer policy
// upstream (recordDropped), counted per sensor. An IMU gap (an interval
// longer than 1.5 nominal periods, e.g. samples lost or rejected) is not
// filled with data: the INS coasts over the missing time on the last rates
// held, with the covariance grown for what that may miss and the
// coning/sculling history restarted (Navigator::bridge); the sample after it is
// then integrated as usual. Gaps are counted (Accounting::imu_gaps, and the
// seconds bridged) and flagged in the solution's health.
//
// Delayed measurements (history_s > 0, the default 2 s). The engine keeps a
// bounded history over the horizon: every sample it processed, in the
// canonical order (time, then IMU / external INS, barometer, scalar
// magnetometer, vector magnetometer, position fix, then sensor id: the order a
// recorder or the simulator writes one epoch in), and before every IMU
// (or external INS) sample a checkpoint of its whole state (INS, filter x and
// P, biases, Tolles-Lawson compensator, pairing, accounting, health). A sample
// that arrives after a later one (vision fixes take hundreds of ms; a
// magnetometer sample may come after the next IMU sample) is inserted at its
// place, the state is restored from the checkpoint before it, and the samples
// from there on are processed again, which brings the solution back to the
// present. The computation is then the in-order one, operation for operation,
// so the solutions after any arrival order within the horizon are
// bit-identical to those of the in-order run. A sample older than the horizon
// (earlier than newest − history_s, or before a sample already finalized) is
// rejected as out of horizon; one with the same time, kind and sensor as a
// sample in the history as a duplicate. The history and the checkpoints are
// allocated at construction (history_entries); nothing is allocated per
// sample. If they fill (more samples per horizon than sized for), the oldest
// are finalized early, which shortens the horizon, and counted.
//
// Outputs: onSolution is the real-time output, called once for each IMU sample
// when it is first processed, in time order (it never waits for a late aid; a
// late aid changes the solutions that follow it; an IMU sample later than
// another IMU sample is fused but not output live). onFinal is called with the solution
// of each IMU sample once no late sample can change it any more (it has left
// the horizon) and at flush(); these are the in-order solutions, whatever the
// arrival order. onUpdate is called once per aiding sample (AidReport: scalar
// magnetometer, position fix, barometer) with its outcome, when it is first
// processed (not again when the history is processed again), and
// onFinalUpdate with its final report, in step with onFinal; a sample rejected
// before the history (non-finite, out of horizon, duplicate of a sample in the
// history) is reported to both at once. With
// history_s = 0 late samples are rejected as time reversal (a sample of one
// sensor earlier than its previous one) or fused at the current time (across
// sensors), and onFinal follows onSolution at once.
//
// setAids, setCompensation and setMagBias apply from the newest sample on:
// they finalize the history first, so a sample older than that arriving later
// is out of horizon.
//
// Closed loop (the default) the IMU drives the INS and external INS samples
// are rejected as disabled; open loop (navigator.loop = Loop::kOpen) the
// external INS drives the filter, a solution comes out after each of its
// samples, and IMU samples are rejected as disabled.
//
// Scalar magnetometer: with Tolles-Lawson coefficients set, each scalar sample
// is paired with the vector magnetometer sample of the same time and
// compensated by the streaming compensator (use backward differences for no
// latency); without coefficients the scalar is taken as already compensated.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "magvis/core/ring_buffer.hpp"

#include "magvis/engine/navigator.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/sample/sample.hpp"
#include "magvis/sample/samples.hpp"
#include "magvis/sample/solution.hpp"

namespace magvis::engine {

// The vocabulary's types (sample/sample.hpp, sample/solution.hpp).
using magvis::Sample;
using magvis::Sensor;
using magvis::Solution;
using magvis::toString;

enum class Outcome : std::uint8_t {
  kFused,
  kNonFinite,
  kTimeReversal,  ///< earlier than the previous sample of the sensor (delayed fusion off)
  kDuplicate,     ///< the same time, kind and sensor as a sample already taken
  kOutOfHorizon,  ///< later than the delayed-fusion horizon allows
  kFuture,        ///< stamped further ahead of the IMU clock than EngineOptions::max_lead_s
  kGate,          ///< χ² gate
  kOffMap,
  kNotCompensated,  ///< scalar sample without its vector sample (or before coefficients)
  kDisabled,        ///< the aid is switched off in the options
  kNumerical,       ///< innovation covariance not positive
  kDropped,         ///< dropped before the engine by a buffer policy (recordDropped)
  /// stamped inside an IMU gap (over 1.5 IMU periods after the last IMU
  /// sample): the state at its time is the held rates' guess, and P does not
  /// hold their error yet (it is added when the gap is bridged)
  kImuGap,
  kCount
};
const char* toString(Outcome o);

struct Accounting {
  std::array<std::array<std::uint64_t, static_cast<std::size_t>(Outcome::kCount)>,
             static_cast<std::size_t>(Sensor::kCount)>
      counts{};
  std::uint64_t imu_gaps = 0;           ///< IMU gaps bridged (not samples: the time between two samples)
  double imu_gap_s = 0.0;               ///< their total length [s]
  std::uint64_t replays = 0;            ///< late samples fused by processing the history again
  std::uint64_t replayed = 0;           ///< samples processed again for them
  std::uint64_t history_overflows = 0;  ///< samples finalized early because the history was full
  /// IMU clock moved beyond max_lead_s, confirmed by the IMU samples that followed (an outage)
  std::uint64_t imu_clock_jumps = 0;
  /// position fixes fused by a re-acquisition after consecutive gated ones
  /// (NavigatorOptions::fix_reacquire_count)
  std::uint64_t fix_reacquisitions = 0;
  std::uint64_t mag_bias_steps = 0;  ///< scalar updates fused as a bias step (NavigatorOptions::mag_step_count)
  std::uint64_t count(Sensor s, Outcome o) const {
    return counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(o)];
  }
  std::uint64_t total(Sensor s) const;
};

/// Health flags of a solution (bits of Solution::health).
enum class HealthFlag : std::uint32_t {
  kImuGap = 1u << 0,      ///< the last IMU interval followed a gap
  kMagTimeout = 1u << 1,  ///< no magnetometer update for mag_timeout_s
  kOffMap = 1u << 2,      ///< the last magnetometer sample was off the map
  kImuTimeout = 1u << 3,  ///< no IMU sample for imu_timeout_s (healthAt only)
};
constexpr std::uint32_t bit(HealthFlag f) { return static_cast<std::uint32_t>(f); }
/// `health & HealthFlag::kImuGap`: the flag's bit of a health word.
constexpr std::uint32_t operator&(std::uint32_t health, HealthFlag f) { return health & bit(f); }

/// What became of one aiding sample (scalar magnetometer, position fix,
/// barometer; the vector magnetometer and the IMU are not aids): the sensor
/// and its id (ScalarMagSample::sensor, PositionFix::source, 0 for the
/// barometer), the sample's time, its outcome and, when it reached the filter
/// (fused, χ² gate, numerical), the filter's report (update.dim > 0).
struct AidReport {
  Sensor sensor = Sensor::kScalarMag;
  std::uint32_t id = 0;
  Time t;
  Outcome outcome = Outcome::kFused;
  filter::UpdateReport update;
  bool reachedFilter() const { return update.dim > 0; }
};

struct EngineOptions {
  NavigatorOptions navigator;
  bool use_mag = true;
  bool use_fixes = true;
  bool use_baro = true;
  double imu_period_s = 0.01;   ///< nominal IMU period [s] (gaps are judged against it)
  double mag_timeout_s = 5.0;   ///< health flag when no magnetometer update for this long [s]
  double imu_timeout_s = 0.05;  ///< health flag when no IMU sample for this long [s] (healthAt)
  double history_s = 2.0;       ///< delayed-fusion horizon [s]; 0: off
  /// A sample stamped more than this ahead of the IMU clock (the newest IMU
  /// or external INS sample taken, the initial time before the first) is
  /// rejected as `future` [s]; 0: off. One such sample must not become the
  /// engine's newest time, or every later sample would be out of the horizon.
  /// It also bounds the IMU gaps bridged at once: after a longer outage the
  /// IMU samples are `future` until max(3, 0.1 s) of them have come in
  /// sequence (each within max_lead_s of the one before); the clock then
  /// moves to them and the gap is bridged (Accounting::imu_clock_jumps).
  double max_lead_s = 10.0;
  /// Capacity of the history in samples; 0: sized from history_s and
  /// imu_period_s (4 entries per IMU period, for the aids, plus 64).
  std::size_t history_entries = 0;
};

class Engine {
 public:
  Engine(const ins::NavState& initial, const EngineOptions& o, std::shared_ptr<const mag::MapStack> maps,
         std::shared_ptr<const mag::MainField> main_field);

  /// Feeds one sample. In time order (IMU first at equal times) it is fused at
  /// once; late within the horizon it is fused at its own time (see above).
  void push(const Sample& s);
  /// Finalizes the history: onFinal for every solution still held. Call at
  /// the end of the stream.
  void flush();
  /// Counts a sample dropped before the engine (e.g. a full input queue).
  void recordDropped(Sensor s, std::uint64_t n = 1);
  /// The real-time output, after every IMU sample processed in order.
  void onSolution(std::function<void(const Solution&)> f) { on_solution_ = std::move(f); }
  /// The final (in-order) solution of every IMU sample, in time order.
  void onFinal(std::function<void(const Solution&)> f) { on_final_ = std::move(f); }
  /// Called once per aiding sample with its outcome, when it is first
  /// processed (the real-time companion of onSolution).
  void onUpdate(std::function<void(const AidReport&)> f) { on_update_ = std::move(f); }
  /// The same with the final reports, interleaved with onFinal in the
  /// in-order sequence (the companion of onFinal).
  void onFinalUpdate(std::function<void(const AidReport&)> f) { on_final_update_ = std::move(f); }
  /// Sets (or replaces) the Tolles-Lawson compensation of the scalar magnetometer.
  Result<void> setCompensation(const mag::TlModel& model, const VecX& coef, Time period, bool use_scalar_as_bt);
  /// Seeds the navigator's magnetic bias estimate [nT].
  void setMagBias(double b_nT);
  /// Seeds the magnetic bias estimate with the level of the compensated
  /// scalar over the map (a coefficient file's, config::TlLevel) when the
  /// first scalar magnetometer sample reaches the navigator: seeded now, the
  /// estimate would decay towards 0 with the bias's correlation time until the
  /// magnetometer starts (`--mag-from`), and the samples then fail the gate.
  void setMagLevel(double level_nT);
  /// Switches aids on or off (e.g. GNSS lost).
  void setAids(bool use_mag, bool use_fixes, bool use_baro);

  /// Counts per sensor and outcome (the samples in the history with their
  /// current outcome).
  Accounting accounting() const;
  const Navigator& navigator() const { return cur_.nav; }
  /// The report of the last scalar magnetometer update that reached the filter.
  const filter::UpdateReport& lastMagReport() const { return cur_.last_mag; }
  /// Health at sensor time `now` (a live input maps its clock to it): the
  /// flags of the last solution, with the IMU and magnetometer timeouts judged
  /// at `now`.
  std::uint32_t healthAt(Time now) const;
  /// Samples the history holds now, and its capacity.
  std::size_t historySize() const { return hist_.size(); }
  std::size_t historyCapacity() const { return hist_.capacity(); }

 private:
  // Everything a checkpoint restores.
  struct Core {
    explicit Core(Navigator n) : nav(std::move(n)) {}
    Navigator nav;
    std::optional<mag::TlCompensator> tl;
    std::optional<ScalarMagSample> pending_scalar;
    std::optional<VectorMagSample> pending_vector;
    Accounting acc;
    std::array<std::optional<Time>, static_cast<std::size_t>(Sensor::kCount)> last_t{};
    filter::UpdateReport last_mag;
    Time last_mag_update;
    std::uint32_t health = 0;
    bool use_mag = true, use_fixes = true, use_baro = true;
    std::optional<double> mag_bias_seed;  ///< setMagLevel's, applied at the first scalar update
  };
  // The canonical order of samples (sample/sample.hpp).
  using Key = SampleKey;
  static constexpr std::size_t kNoCheckpoint = ~std::size_t{0};
  struct Entry {
    Key key;
    Sample sample;
    std::size_t checkpoint = kNoCheckpoint;  ///< slot of the state saved before it
    bool has_solution = false;
    Solution solution;
    /// The aid reports made while processing it (a scalar or vector sample
    /// can settle a pending scalar sample as well as its own).
    std::array<AidReport, 2> reports{};
    std::uint8_t n_reports = 0;
  };

  bool delayed() const { return o_.history_s > 0.0; }
  void count(Sensor s, Outcome o) { ++cur_.acc.counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(o)]; }
  void countOutside(Sensor s, Outcome o) {
    ++outside_.counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(o)];
  }
  void process(Entry& e, bool live);
  void append(const Sample& s, const Key& k);
  void late(const Sample& s, const Key& k);
  void saveCheckpoint(Entry& e, bool new_slot);
  void finalizeFront(std::size_t n);
  void evictOld();
  void makeRoom(bool checkpoint);
  void processImu(const ImuSample& s);
  void processScalar(const ScalarMagSample& s);
  void processVector(const VectorMagSample& s);
  void processBaro(const BaroSample& s);
  void processFix(const PositionFix& s);
  void processExternalIns(const InsSolutionSample& s);
  void emitSolution(Time t);
  void pairMag();
  void fuseMag(const ScalarMagSample& s, double compensated_nT);
  /// An aid stamped inside an IMU gap is counted as Outcome::kImuGap (true) and not fused.
  bool declinedInImuGap(Sensor s, std::uint32_t id, Time t);
  /// Counts an aid sample's outcome and reports it (live now, final with its entry).
  void settleAid(Sensor s, std::uint32_t id, Time t, Outcome o, const filter::UpdateReport& r = {});
  /// An aid sample rejected before the history: counted and reported live and final at once.
  void rejectOutside(const Sample& s, Outcome o);
  void emitFinal(const Entry& e);
  Outcome outcomeOf(const filter::UpdateReport& r) const;
  bool inOrder(Sensor s, Time t);
  bool inOrder(Sensor s, std::uint32_t id, Time t);

  EngineOptions o_;
  Core cur_;
  Accounting outside_;  ///< rejections before the history (never rolled back)
  RingBuffer<Entry> hist_;
  std::vector<Core> checkpoints_;
  std::vector<std::size_t> free_slots_;  ///< checkpoints no entry holds (capacity reserved)
  std::optional<Key> finalized_;         ///< the newest key that has left the history
  Time horizon_;
  Time max_lead_;
  Time imu_clock_;  ///< the newest IMU (or external INS) sample taken
  /// IMU samples in sequence beyond max_lead_ (rejected as future so far):
  /// the newest one's time and how many.
  Time lead_t_;
  std::uint32_t lead_run_ = 0;
  std::uint32_t lead_confirm_ = 3;  ///< how many confirm a jump of the IMU clock
  Entry* current_ = nullptr;        ///< the entry being processed
  std::optional<Time> last_live_;   ///< time of the last solution output live
  bool live_ = true;
  Entry scratch_;  ///< the entry of a sample processed without history
  std::function<void(const Solution&)> on_solution_;
  std::function<void(const Solution&)> on_final_;
  std::function<void(const AidReport&)> on_update_;
  std::function<void(const AidReport&)> on_final_update_;
};

}  // namespace magvis::engine
