#include "magvis/engine/engine.hpp"

#include <algorithm>
#include <cmath>

#include "magvis/core/assert.hpp"

namespace magvis::engine {

const char* toString(Outcome o) {
  switch (o) {
    case Outcome::kFused: return "fused";
    case Outcome::kNonFinite: return "non_finite";
    case Outcome::kTimeReversal: return "time_reversal";
    case Outcome::kDuplicate: return "duplicate";
    case Outcome::kOutOfHorizon: return "out_of_horizon";
    case Outcome::kFuture: return "future";
    case Outcome::kGate: return "chi2_gate";
    case Outcome::kOffMap: return "off_map";
    case Outcome::kNotCompensated: return "not_compensated";
    case Outcome::kDisabled: return "disabled";
    case Outcome::kNumerical: return "numerical";
    case Outcome::kDropped: return "dropped";
    case Outcome::kImuGap: return "imu_gap";
    case Outcome::kCount: break;
  }
  return "?";
}

std::uint64_t Accounting::total(Sensor s) const {
  std::uint64_t n = 0;
  for (std::uint64_t c : counts[static_cast<std::size_t>(s)]) n += c;
  return n;
}

namespace {

bool finite(const Sample& s) {
  return std::visit(
      [](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, ImuSample>)
          return x.dtheta_b.allFinite() && x.dv_b.allFinite() && x.dt.nanoseconds() > 0;
        if constexpr (std::is_same_v<T, ScalarMagSample>) return std::isfinite(x.value_nT);
        if constexpr (std::is_same_v<T, VectorMagSample>) return x.B_b_nT.allFinite();
        if constexpr (std::is_same_v<T, BaroSample>) return std::isfinite(x.alt_m);
        if constexpr (std::is_same_v<T, PositionFix>)
          return std::isfinite(x.lat_rad) && std::isfinite(x.lon_rad) && std::isfinite(x.h_m) &&
                 x.cov_ned_m2.allFinite();
        if constexpr (std::is_same_v<T, InsSolutionSample>)
          return std::isfinite(x.lat_rad) && std::isfinite(x.lon_rad) && std::isfinite(x.h_m) && x.v_eb_n.allFinite() &&
                 x.q_n_b.coeffs().allFinite() && x.f_ib_n.allFinite();
      },
      s);
}

bool drives(const Sample& s) {
  return std::holds_alternative<ImuSample>(s) || std::holds_alternative<InsSolutionSample>(s);
}

std::size_t imuPerHorizon(const EngineOptions& o) {
  if (!(o.history_s > 0.0)) return 0;
  return static_cast<std::size_t>(std::ceil(o.history_s / o.imu_period_s)) + 2;
}
std::size_t entriesFor(const EngineOptions& o) {
  if (!(o.history_s > 0.0)) return 1;
  return o.history_entries > 0 ? o.history_entries : 4 * imuPerHorizon(o) + 64;
}
std::size_t checkpointsFor(const EngineOptions& o) {
  if (!(o.history_s > 0.0)) return 1;
  const std::size_t n = imuPerHorizon(o);
  return std::min(entriesFor(o), n + n / 2 + 8);
}

}  // namespace

Engine::Engine(const ins::NavState& initial, const EngineOptions& o, std::shared_ptr<const mag::MapStack> maps,
               std::shared_ptr<const mag::MainField> main_field)
    : o_(o),
      cur_(Navigator(initial, o.navigator, std::move(maps), std::move(main_field))),
      hist_(entriesFor(o), Entry{}),
      checkpoints_(checkpointsFor(o), cur_),
      horizon_(Time::fromSeconds(o.history_s)),
      max_lead_(Time::fromSeconds(o.max_lead_s)),
      imu_clock_(initial.t),
      lead_confirm_(static_cast<std::uint32_t>(std::max(3.0, std::ceil(0.1 / o.imu_period_s)))) {
  MAGVIS_ASSERT(o.imu_period_s > 0.0, "EngineOptions::imu_period_s must be positive");
  cur_.last_mag_update = initial.t;
  cur_.use_mag = o.use_mag;
  cur_.use_fixes = o.use_fixes;
  cur_.use_baro = o.use_baro;
  free_slots_.reserve(checkpoints_.size());
  for (std::size_t i = checkpoints_.size(); i-- > 0;) free_slots_.push_back(i);
}

Result<void> Engine::setCompensation(const mag::TlModel& model, const VecX& coef, Time period, bool use_scalar_as_bt) {
  auto c = mag::TlCompensator::create(model, coef, period, use_scalar_as_bt);
  if (!c) return c.error();
  flush();
  cur_.tl.emplace(std::move(*c));
  return {};
}

void Engine::setMagBias(double b_nT) {
  flush();
  cur_.nav.setMagBias(b_nT);
}

void Engine::setMagLevel(double level_nT) {
  flush();
  cur_.mag_bias_seed = level_nT;
}

void Engine::setAids(bool use_mag, bool use_fixes, bool use_baro) {
  flush();
  cur_.use_mag = use_mag;
  cur_.use_fixes = use_fixes;
  cur_.use_baro = use_baro;
}

Accounting Engine::accounting() const {
  Accounting a = cur_.acc;
  for (std::size_t s = 0; s < a.counts.size(); ++s)
    for (std::size_t k = 0; k < a.counts[s].size(); ++k) a.counts[s][k] += outside_.counts[s][k];
  a.replays += outside_.replays;
  a.replayed += outside_.replayed;
  a.history_overflows += outside_.history_overflows;
  a.imu_clock_jumps += outside_.imu_clock_jumps;
  return a;
}

void Engine::recordDropped(Sensor s, std::uint64_t n) {
  outside_.counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(Outcome::kDropped)] += n;
}

std::uint32_t Engine::healthAt(Time now) const {
  std::uint32_t h = cur_.health & ~(bit(HealthFlag::kMagTimeout) | bit(HealthFlag::kImuTimeout));
  const auto&
      last_imu = cur_.last_t[static_cast<std::size_t>(cur_.nav.openLoop() ? Sensor::kInsSolution : Sensor::kImu)];
  const Time since_imu = now - (last_imu ? *last_imu : cur_.nav.state().t);
  if (since_imu.seconds() > o_.imu_timeout_s) h |= bit(HealthFlag::kImuTimeout);
  if ((now - cur_.last_mag_update).seconds() > o_.mag_timeout_s) h |= bit(HealthFlag::kMagTimeout);
  return h;
}

bool Engine::inOrder(Sensor s, Time t) {
  auto& last = cur_.last_t[static_cast<std::size_t>(s)];
  if (last && t <= *last) {
    count(s, t == *last ? Outcome::kDuplicate : Outcome::kTimeReversal);
    return false;
  }
  last = t;
  return true;
}

// The same for an aid sample, whose rejection is reported.
bool Engine::inOrder(Sensor s, std::uint32_t id, Time t) {
  auto& last = cur_.last_t[static_cast<std::size_t>(s)];
  if (last && t <= *last) {
    settleAid(s, id, t, t == *last ? Outcome::kDuplicate : Outcome::kTimeReversal);
    return false;
  }
  last = t;
  return true;
}

void Engine::settleAid(Sensor s, std::uint32_t id, Time t, Outcome o, const filter::UpdateReport& r) {
  count(s, o);
  AidReport a;
  a.sensor = s;
  a.id = id;
  a.t = t;
  a.outcome = o;
  a.update = r;
  if (current_ && current_->n_reports < current_->reports.size()) current_->reports[current_->n_reports++] = a;
  if (live_ && on_update_) on_update_(a);
}

namespace {
// The aid report of a sample (sensor, id, time), or false for the IMU, the
// vector magnetometer and the external INS.
bool aidOf(const Sample& s, AidReport& a) {
  if (const auto* m = std::get_if<ScalarMagSample>(&s)) {
    a.sensor = Sensor::kScalarMag;
    a.id = m->sensor;
    a.t = m->t;
    return true;
  }
  if (const auto* f = std::get_if<PositionFix>(&s)) {
    a.sensor = Sensor::kPositionFix;
    a.id = f->source;
    a.t = f->t;
    return true;
  }
  if (const auto* b = std::get_if<BaroSample>(&s)) {
    a.sensor = Sensor::kBaro;
    a.id = 0;
    a.t = b->t;
    return true;
  }
  return false;
}
}  // namespace

void Engine::rejectOutside(const Sample& s, Outcome o) {
  countOutside(sensorOf(s), o);
  AidReport a;
  if (!aidOf(s, a)) return;
  a.outcome = o;
  if (on_update_) on_update_(a);
  if (on_final_update_) on_final_update_(a);
}

void Engine::emitFinal(const Entry& e) {
  if (on_final_update_)
    for (std::uint8_t i = 0; i < e.n_reports; ++i) on_final_update_(e.reports[i]);
  if (e.has_solution && on_final_) on_final_(e.solution);
}

Outcome Engine::outcomeOf(const filter::UpdateReport& r) const {
  if (r.accepted) return Outcome::kFused;
  if (r.reason == filter::RejectReason::kGate) return Outcome::kGate;
  return Outcome::kNumerical;
}

void Engine::push(const Sample& s) {
  if (!finite(s)) {
    rejectOutside(s, Outcome::kNonFinite);
    return;
  }
  const Time t = keyOf(s).t;
  if (max_lead_ > Time{} && t > imu_clock_ + max_lead_) {
    // One sample ahead is a corrupt stamp; IMU samples that keep coming in
    // sequence beyond the bound are the IMU after an outage: the clock
    // follows them once enough have come.
    if (!drives(s)) {
      rejectOutside(s, Outcome::kFuture);
      return;
    }
    lead_run_ = lead_run_ && t > lead_t_ && !(t > lead_t_ + max_lead_) ? lead_run_ + 1 : 1;
    lead_t_ = t;
    if (lead_run_ < lead_confirm_) {
      rejectOutside(s, Outcome::kFuture);
      return;
    }
    ++outside_.imu_clock_jumps;
  }
  if (drives(s)) lead_run_ = 0;
  if (drives(s) && t > imu_clock_) imu_clock_ = t;
  if (!delayed()) {
    scratch_.sample = s;
    process(scratch_, true);
    emitFinal(scratch_);
    return;
  }
  const Key k = keyOf(s);
  if (hist_.empty() || hist_.back().key < k)
    append(s, k);
  else
    late(s, k);
}

void Engine::process(Entry& e, bool live) {
  current_ = &e;
  live_ = live;
  e.has_solution = false;
  e.n_reports = 0;
  std::visit(
      [this](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, ImuSample>) processImu(x);
        if constexpr (std::is_same_v<T, ScalarMagSample>) processScalar(x);
        if constexpr (std::is_same_v<T, VectorMagSample>) processVector(x);
        if constexpr (std::is_same_v<T, BaroSample>) processBaro(x);
        if constexpr (std::is_same_v<T, PositionFix>) processFix(x);
        if constexpr (std::is_same_v<T, InsSolutionSample>) processExternalIns(x);
      },
      e.sample);
  current_ = nullptr;
}

// The state before entry e, in a new slot (a new entry) or its own.
void Engine::saveCheckpoint(Entry& e, bool new_slot) {
  if (new_slot) {
    MAGVIS_ASSERT(!free_slots_.empty(), "no free checkpoint (makeRoom first)");
    e.checkpoint = free_slots_.back();
    free_slots_.pop_back();
  }
  checkpoints_[e.checkpoint] = cur_;
}

void Engine::append(const Sample& s, const Key& k) {
  makeRoom(drives(s));
  Entry& e = hist_.pushBack(Entry{});
  e.key = k;
  e.sample = s;
  e.checkpoint = kNoCheckpoint;
  // Every IMU sample starts a segment that can be restored; so does the
  // oldest entry, whatever it is.
  if (drives(s) || hist_.size() == 1) saveCheckpoint(e, true);
  process(e, true);
  evictOld();
}

void Engine::late(const Sample& s, const Key& k) {
  if (k.t < hist_.back().key.t - horizon_ || (finalized_ && !(*finalized_ < k))) {
    rejectOutside(s, Outcome::kOutOfHorizon);
    return;
  }
  makeRoom(true);
  if (finalized_ && !(*finalized_ < k)) {  // makeRoom finalized past it
    rejectOutside(s, Outcome::kOutOfHorizon);
    return;
  }
  // First entry with a key above k (hist_ is sorted; k is below the newest).
  std::size_t lo = 0, hi = hist_.size();
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (k < hist_[mid].key)
      hi = mid;
    else
      lo = mid + 1;
  }
  const std::size_t p = lo;
  if (p > 0 && hist_[p - 1].key == k) {
    rejectOutside(s, Outcome::kDuplicate);
    return;
  }
  // The newest checkpoint at or before p (the front always has one).
  std::size_t d = std::min(p, hist_.size() - 1);
  while (hist_[d].checkpoint == kNoCheckpoint) --d;
  const std::size_t restore = hist_[d].checkpoint;  // d stays the first to process (the new entry if d == p)
  Entry& e = hist_.insert(p, Entry{});
  e.key = k;
  e.sample = s;
  e.checkpoint = kNoCheckpoint;
  if (drives(s) || p == 0) {  // the front keeps a checkpoint
    e.checkpoint = free_slots_.back();
    free_slots_.pop_back();
  }
  cur_ = checkpoints_[restore];
  Accounting& stats = outside_;
  ++stats.replays;
  for (std::size_t i = d; i < hist_.size(); ++i) {
    Entry& x = hist_[i];
    if (x.checkpoint != kNoCheckpoint) saveCheckpoint(x, false);
    process(x, i == p);
    if (i != p) ++stats.replayed;
  }
  evictOld();
}

// Hands the solutions of the n oldest entries to onFinal and drops them.
void Engine::finalizeFront(std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Entry& e = hist_.front();
    emitFinal(e);
    if (e.checkpoint != kNoCheckpoint) free_slots_.push_back(e.checkpoint);
    finalized_ = e.key;
    hist_.popFront();
  }
}

// Drops the oldest segments no late sample inside the horizon can need: a
// segment goes when the checkpoint after it is older than newest − horizon.
void Engine::evictOld() {
  const Time limit = hist_.back().key.t - horizon_;
  for (;;) {
    std::size_t j = 1;
    while (j < hist_.size() && hist_[j].checkpoint == kNoCheckpoint) ++j;
    if (j >= hist_.size() || !(hist_[j].key.t < limit)) return;
    finalizeFront(j);
  }
}

// Frees one entry (and one checkpoint if one is needed) by finalizing the
// oldest segment early; counted, as it shortens the horizon.
void Engine::makeRoom(bool checkpoint) {
  while (!hist_.empty() && (hist_.full() || (checkpoint && free_slots_.empty()))) {
    std::size_t j = 1;
    while (j < hist_.size() && hist_[j].checkpoint == kNoCheckpoint) ++j;
    outside_.history_overflows += j;
    finalizeFront(j);
  }
}

void Engine::flush() {
  if (delayed()) finalizeFront(hist_.size());
}

void Engine::processImu(const ImuSample& s) {
  const auto& last = cur_.last_t[static_cast<std::size_t>(Sensor::kImu)];
  const bool gap = last && (s.t - *last).seconds() > 1.5 * o_.imu_period_s;
  if (!inOrder(Sensor::kImu, s.t)) return;
  if (cur_.nav.openLoop()) {
    count(Sensor::kImu, Outcome::kDisabled);
    return;
  }
  cur_.health &= ~bit(HealthFlag::kImuGap);
  if (gap) {
    // The interval before this sample's own is missing: coast over it on the
    // held rates (covariance grown for them), then integrate the sample.
    cur_.health |= bit(HealthFlag::kImuGap);
    const Time start = s.t - s.dt;
    cur_.acc.imu_gap_s += (start - cur_.nav.state().t).seconds();
    ++cur_.acc.imu_gaps;
    cur_.nav.bridge(start);
  }
  cur_.nav.imu(s);
  count(Sensor::kImu, Outcome::kFused);
  emitSolution(s.t);
}

void Engine::processExternalIns(const InsSolutionSample& s) {
  if (!inOrder(Sensor::kInsSolution, s.t)) return;
  if (!cur_.nav.openLoop()) {
    count(Sensor::kInsSolution, Outcome::kDisabled);
    return;
  }
  cur_.nav.externalIns(s);
  count(Sensor::kInsSolution, Outcome::kFused);
  emitSolution(s.t);
}

void Engine::emitSolution(Time t) {
  if ((t - cur_.last_mag_update).seconds() > o_.mag_timeout_s)
    cur_.health |= bit(HealthFlag::kMagTimeout);
  else
    cur_.health &= ~bit(HealthFlag::kMagTimeout);
  Solution& sol = current_->solution;
  sol.t = t;
  sol.state = cur_.nav.state();
  sol.sigma = cur_.nav.sigma();
  sol.cov_nav = cur_.nav.P().topLeftCorner<9, 9>();
  sol.health = cur_.health;
  sol.mag_bias_nT = cur_.nav.magBias();
  current_->has_solution = true;
  // Live output once per IMU sample, in time order: a late IMU sample (after
  // a later one) is not output live, one that is late only behind aids
  // stamped ahead of it is.
  if (live_ && (!last_live_ || t > *last_live_)) {
    last_live_ = t;
    if (on_solution_) on_solution_(sol);
  }
}

void Engine::processVector(const VectorMagSample& s) {
  if (!inOrder(Sensor::kVectorMag, s.t)) return;
  if (!cur_.tl) {
    count(Sensor::kVectorMag, Outcome::kDisabled);
    return;
  }
  if (cur_.pending_vector) count(Sensor::kVectorMag, Outcome::kNotCompensated);  // its scalar never came
  cur_.pending_vector = s;
  pairMag();
}

void Engine::processScalar(const ScalarMagSample& s) {
  if (!inOrder(Sensor::kScalarMag, s.sensor, s.t)) return;
  if (!cur_.use_mag) {
    settleAid(Sensor::kScalarMag, s.sensor, s.t, Outcome::kDisabled);
    return;
  }
  if (!cur_.tl) {
    fuseMag(s, s.value_nT);
    return;
  }
  if (cur_.pending_scalar)  // its vector never came
    settleAid(Sensor::kScalarMag, cur_.pending_scalar->sensor, cur_.pending_scalar->t, Outcome::kNotCompensated);
  cur_.pending_scalar = s;
  pairMag();
}

// A scalar and a vector sample of the same time, in either order, are
// compensated together; an unmatched older one is rejected.
void Engine::pairMag() {
  auto& sc = cur_.pending_scalar;
  auto& ve = cur_.pending_vector;
  if (!sc || !ve) return;
  if (sc->t != ve->t) {
    if (sc->t < ve->t) {
      settleAid(Sensor::kScalarMag, sc->sensor, sc->t, Outcome::kNotCompensated);
      sc.reset();
    } else {
      count(Sensor::kVectorMag, Outcome::kNotCompensated);
      ve.reset();
    }
    return;
  }
  const auto out = cur_.tl->push(sc->t, ve->B_b_nT, sc->value_nT);
  count(Sensor::kVectorMag, Outcome::kFused);
  const ScalarMagSample scalar = *sc;
  sc.reset();
  ve.reset();
  // Without a compensated value, or with one whose derivative terms had no
  // previous sample (backward differences at a start or after a gap: off by
  // up to several nT, enough to collapse the bias's variance on one bad
  // sample and gate every later one), the sample is not fused.
  if (!out || out->derivative_missing) {
    settleAid(Sensor::kScalarMag, scalar.sensor, scalar.t, Outcome::kNotCompensated);
    return;
  }
  fuseMag(scalar, out->compensated_nT);
}

// An aid stamped over 1.5 IMU periods after the last IMU sample (closed loop)
// falls in an IMU gap: no IMU has carried the state to its time. Fused, it
// would be evaluated at the state predicted on held rates, with a covariance
// that does not yet hold their error and a Jacobian carried back over
// seconds (after a 5 s outage in the soak hour, 49 magnetometer samples and
// a fix were). It is declined and counted; when the IMU resumes, the gap is
// bridged and the aids after it are fused. An aid that arrives before IMU
// samples that are only late is declined until they come: they replay the
// history, and it is fused then.
bool Engine::declinedInImuGap(Sensor s, std::uint32_t id, Time t) {
  if (cur_.nav.openLoop()) return false;
  const auto& last = cur_.last_t[static_cast<std::size_t>(Sensor::kImu)];
  if (!last || !((t - *last).seconds() > 1.5 * o_.imu_period_s)) return false;
  settleAid(s, id, t, Outcome::kImuGap);
  return true;
}

void Engine::fuseMag(const ScalarMagSample& s, double compensated_nT) {
  if (declinedInImuGap(Sensor::kScalarMag, s.sensor, s.t)) return;
  if (cur_.mag_bias_seed) {
    cur_.nav.setMagBias(*cur_.mag_bias_seed);
    cur_.mag_bias_seed.reset();
  }
  const std::uint64_t steps = cur_.nav.magSteps();
  cur_.last_mag = cur_.nav.updateScalarMag(s.t, compensated_nT);
  cur_.acc.mag_bias_steps += cur_.nav.magSteps() - steps;
  if (cur_.nav.lastOffMap()) {
    cur_.health |= bit(HealthFlag::kOffMap);
    settleAid(Sensor::kScalarMag, s.sensor, s.t, Outcome::kOffMap);
    return;
  }
  cur_.health &= ~bit(HealthFlag::kOffMap);
  const Outcome o = outcomeOf(cur_.last_mag);
  if (o == Outcome::kFused) cur_.last_mag_update = s.t;
  settleAid(Sensor::kScalarMag, s.sensor, s.t, o, cur_.last_mag);
}

void Engine::processBaro(const BaroSample& s) {
  if (!inOrder(Sensor::kBaro, 0, s.t)) return;
  if (!cur_.use_baro) {
    settleAid(Sensor::kBaro, 0, s.t, Outcome::kDisabled);
    return;
  }
  if (declinedInImuGap(Sensor::kBaro, 0, s.t)) return;
  const filter::UpdateReport r = cur_.nav.updateBaro(s);
  settleAid(Sensor::kBaro, 0, s.t, outcomeOf(r), r);
}

void Engine::processFix(const PositionFix& s) {
  if (!inOrder(Sensor::kPositionFix, s.source, s.t)) return;
  if (!cur_.use_fixes) {
    settleAid(Sensor::kPositionFix, s.source, s.t, Outcome::kDisabled);
    return;
  }
  if (declinedInImuGap(Sensor::kPositionFix, s.source, s.t)) return;
  const filter::UpdateReport r = cur_.nav.updatePositionFix(s);
  if (cur_.nav.lastReacquired()) ++cur_.acc.fix_reacquisitions;
  settleAid(Sensor::kPositionFix, s.source, s.t, outcomeOf(r), r);
}

}  // namespace magvis::engine
