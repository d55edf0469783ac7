#include "magvis/session/session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "magvis/core/assert.hpp"
#include "magvis/ins/nav_error.hpp"

namespace magvis::session {

namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The solution's covariance is a covariance: every state's σ finite (a
// negative variance gives a NaN σ) and the position-velocity-tilt block
// positive definite (its Cholesky factorisation succeeds).
bool covariancePositive(const engine::Solution& s) {
  if (!s.sigma.allFinite() || !s.cov_nav.allFinite()) return false;
  return Eigen::LLT<Mat<kNavErrorStates, kNavErrorStates>>(s.cov_nav).info() == Eigen::Success;
}
}  // namespace

// One engine with its evaluation. The evaluation and the CRLB follow the
// engine's final stream; the truth waits in `truth` until the stream has
// reached its time.
struct Session::Lane {
  LaneSpec spec;
  std::unique_ptr<engine::Engine> engine;
  std::optional<engine::Crlb> crlb;
  std::unique_ptr<RunOutput> out;
  LaneResult result;
  std::deque<TruthSample> truth;
  std::deque<PositionFix> fixes;  ///< pushed, waiting for their final report (the CRLB takes their covariance)
  std::optional<Time> crlb_t;     ///< the CRLB's last truth time
  std::optional<engine::Solution> last_final;
  double crlb_sum2 = 0.0;
  std::size_t crlb_n = 0;
  const Session* session = nullptr;

  bool epoch(Time t) const {
    const auto ns = static_cast<std::int64_t>(std::llround(session->o_.schedule.epoch_s * 1e9));
    return ns > 0 && t.nanoseconds() % ns == 0;
  }
  bool evaluated(Time t) const {
    const auto& from = session->o_.schedule.evaluate_from;
    if (from) return !(t < *from);
    return session->lost_ && !(t < session->loss_t_);
  }

  /// Pushes a sample into the engine, timing it.
  void push(const engine::Sample& x) {
    const auto t0 = std::chrono::steady_clock::now();
    engine->push(x);
    result.engine_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void pushFix(const PositionFix& f) {
    push(f);
    if (crlb) fixes.push_back(f);
  }

  void final(const engine::Solution& s) {
    if (out) out->solution(s);
    last_final = s;
    pump();
  }

  void addTruth(const TruthSample& t) {
    truth.push_back(t);
    pump();
  }

  // The truth samples the final stream has reached: the CRLB's propagation,
  // and the evaluation at the epochs.
  void pump() {
    while (last_final && !truth.empty() && !(last_final->t < truth.front().t)) {
      const TruthSample t = truth.front();
      truth.pop_front();
      if (crlb) {
        if (crlb_t) crlb->truth(t, (t.t - *crlb_t).seconds());
        crlb_t = t.t;
      }
      if (t.t == last_final->t && epoch(t.t)) evaluate(t, *last_final);
    }
  }

  void evaluate(const TruthSample& t, const engine::Solution& s) {
    Vec2 crlb_sigma(kNan, kNan);
    if (crlb) crlb_sigma = crlb->P().topLeftCorner<2, 2>().diagonal().cwiseSqrt();
    const Vec2 sigma = s.cov_nav.topLeftCorner<2, 2>().diagonal().cwiseSqrt();
    if (out) out->truth(t, s.state, sigma, crlb_sigma, session->insError(t.t));
    if (!evaluated(t.t)) return;
    result.nees.push_back(result.eval.add(t, s.state, s.cov_nav));
    if (!covariancePositive(s)) ++result.cov_not_pd;
    if (crlb) {
      crlb_sum2 += crlb->horizontal() * crlb->horizontal();
      ++crlb_n;
    }
    if (session->o_.over_water && session->o_.over_water(t)) {
      ++result.water_epochs;
      const double e = ins::navError(eval::truthState(t), s.state).horizontal();
      result.water_max_err_m = std::isnan(result.water_max_err_m) ? e : std::max(result.water_max_err_m, e);
    }
  }

  void finalUpdate(const engine::AidReport& a) {
    if (out) out->update(a);
    if (!a.reachedFilter()) {
      if (a.sensor == engine::Sensor::kPositionFix) dropFixesUpTo(a);
      return;
    }
    if (a.sensor == engine::Sensor::kScalarMag && evaluated(a.t)) {
      result.eval.nis.add(a.update.nis);
      if (a.update.accepted) result.eval.nis_accepted.add(a.update.nis);
    }
    if (!crlb) return;
    switch (a.sensor) {
      case engine::Sensor::kScalarMag: crlb->magnetometer(); break;
      case engine::Sensor::kBaro: crlb->baro(); break;
      case engine::Sensor::kPositionFix:
        if (auto f = dropFixesUpTo(a)) crlb->positionFix(*f);
        break;
      default: break;
    }
  }

  // The pushed fix the report is about (and those before it, which the engine
  // rejected before the history: they have been reported already).
  std::optional<PositionFix> dropFixesUpTo(const engine::AidReport& a) {
    while (!fixes.empty()) {
      const PositionFix f = fixes.front();
      if (a.t < f.t) return std::nullopt;
      fixes.pop_front();
      if (f.t == a.t && f.source == a.id) return f;
    }
    return std::nullopt;
  }
};

Session::Session(SessionOptions o) : o_(std::move(o)) {}
Session::~Session() = default;

Result<std::unique_ptr<Session>> Session::create(SessionOptions o, std::unique_ptr<VisionAid> vision) {
  if (o.lanes.empty()) return Error{"a session needs at least one lane"};
  if (!o.maps || !o.field) return Error{"a session needs the map stack and the main field"};
  std::unique_ptr<Session> s(new Session(std::move(o)));
  s->vision_ = std::move(vision);
  const SessionOptions& so = s->o_;
  if (so.schedule.calibration) {
    const auto [t0, t1] = *so.schedule.calibration;
    s->calibration_.emplace(t0, t1, so.calibration_fit);
    s->calibrating_ = true;
  }
  for (std::size_t k = 0; k < so.lanes.size(); ++k) {
    const LaneSpec& spec = so.lanes[k];
    if (spec.vision && !s->vision_) return Error{"lane '" + spec.name + "' takes vision fixes, but there is no camera"};
    auto lane = std::make_unique<Lane>();
    lane->spec = spec;
    lane->session = s.get();
    lane->result.name = spec.name;
    lane->result.key = spec.key;
    lane->engine = std::make_unique<engine::Engine>(so.start, so.engine, so.maps, so.field);
    if (spec.mag && so.compensation) {
      if (auto r = lane->engine->setCompensation(so.compensation->model, so.compensation->coef, so.compensation->period,
                                                 so.compensation->use_scalar_as_bt);
          !r)
        return r.error();
      lane->engine->setMagLevel(so.compensation->level_nT);
    }
    if (spec.crlb) lane->crlb.emplace(so.engine.navigator, so.maps);
    if (!spec.out_dir.empty()) {
      auto out = RunOutput::create(spec.out_dir, spec.h5_every, spec.csv_every);
      if (!out) return out.error();
      lane->out = std::move(*out);
    }
    Lane* l = lane.get();
    // The start as the first "solution", so that a truth epoch at the start
    // time (before any IMU sample) is evaluated too.
    engine::Solution first;
    first.t = so.start.t;
    first.state = so.start;
    const filter::StateMat P0 = engine::initialCovariance(so.engine.navigator);
    first.sigma = P0.diagonal().cwiseSqrt();
    first.cov_nav = P0.topLeftCorner<9, 9>();
    l->last_final = first;
    Session* self = s.get();
    const bool records_positions = k == 0;
    l->engine->onFinal([l, self, records_positions](const engine::Solution& x) {
      if (records_positions && self->calibration_ && !self->calibration_->done())
        self->calib_positions_.emplace_back(x.t, x.state.lla);
      l->final(x);
    });
    l->engine->onFinalUpdate([l](const engine::AidReport& a) { l->finalUpdate(a); });
    if (spec.vision) {
      VisionAid* v = s->vision_.get();
      l->engine->onUpdate([v](const engine::AidReport& a) {
        if (a.sensor == engine::Sensor::kPositionFix && a.id == kVisionFixSource)
          v->engineOutcome(a.outcome == engine::Outcome::kFused);
      });
    }
    if (spec.ins_reference) s->ins_lane_ = k;
    s->lanes_.push_back(std::move(lane));
  }
  s->mag_on_ = !so.schedule.mag_from_loss && !(so.start.t < so.schedule.mag_from);
  s->applyAids();
  return s;
}

const engine::Engine& Session::engine(std::size_t lane) const { return *lanes_.at(lane)->engine; }

double Session::insError(Time t) const {
  for (auto it = ins_errors_.rbegin(); it != ins_errors_.rend(); ++it)
    if (it->first == t) return it->second;
  return kNan;
}

void Session::applyAids() {
  settle();
  const AidSchedule& a = o_.schedule;
  for (auto& l : lanes_) {
    const bool mag = a.use_mag && l->spec.mag && mag_on_;
    const bool fixes = a.use_fixes && (!lost_ || l->spec.fixes_after_loss);
    l->engine->setAids(mag, fixes, a.use_baro);
  }
}

void Session::loseGnss(Time t) {
  if (lost_) return;
  settle();
  lost_ = true;
  loss_t_ = t;
  if (o_.schedule.mag_from_loss) mag_on_ = true;
  applyAids();
}

// The schedule's switches due at time t (before the sample of time t).
void Session::advance(Time t) {
  last_t_ = t;
  const AidSchedule& a = o_.schedule;
  if (!lost_ && a.gnss_until && *a.gnss_until < t) loseGnss(t);
  if (!mag_on_ && a.use_mag && !a.mag_from_loss && !(t < a.mag_from)) {
    mag_on_ = true;
    applyAids();
  }
}

Result<void> Session::imu(const ImuSample& s) {
  advance(s.t);
  releaseFixes(s.t);
  collectVision(s.t);
  for (auto& l : lanes_) l->push(s);
  if (vision_ && !vision_->frameError().empty()) return Error{vision_->frameError()};
  return {};
}

void Session::truth(const TruthSample& t) {
  Lane* ins_lane = ins_lane_ < lanes_.size() ? lanes_[ins_lane_].get() : nullptr;
  if (!lanes_.empty() && lanes_.front()->epoch(t.t)) {
    const ins::NavState tr = eval::truthState(t);
    if (ins_lane) {
      ins_errors_.emplace_back(t.t, ins::navError(tr, ins_lane->engine->navigator().state()).horizontal());
      while (ins_errors_.size() > 600) ins_errors_.pop_front();
    }
    for (auto& l : lanes_)
      if (l->evaluated(t.t)) {
        const ins::NavError e = ins::navError(tr, l->engine->navigator().state());
        l->result.live.add(e.dp_n.x(), e.dp_n.y());
      }
  }
  for (auto& l : lanes_) l->addTruth(t);
}

void Session::baro(const BaroSample& b) {
  advance(b.t);
  for (auto& l : lanes_) l->push(b);
}

void Session::scalarMag(const ScalarMagSample& s) {
  advance(s.t);
  last_scalar_nT_ = s.value_nT;
  for (auto& l : lanes_) l->push(s);
}

Result<void> Session::vectorMag(const VectorMagSample& v) {
  advance(v.t);
  if (calibration_ && !calibration_->done()) {
    if (o_.schedule.calibration && calibration_->due(v.t)) {
      if (auto r = fitCalibration(); !r) return r;
    } else if (calibrating_) {
      calib_samples_.push_back(CalibrationSample{v.t, v.B_b_nT, last_scalar_nT_});
    }
  }
  for (auto& l : lanes_) l->push(v);
  return {};
}

void Session::fix(const PositionFix& f) {
  advance(f.t);
  if (o_.engine.history_s > 0.0 && f.t < f.available)
    pending_fixes_.push_back(f);
  else
    deliverFix(f);
}

void Session::releaseFixes(Time now) {
  while (!pending_fixes_.empty() && !(now < pending_fixes_.front().available)) {
    deliverFix(pending_fixes_.front());
    pending_fixes_.pop_front();
  }
}

void Session::deliverFix(const PositionFix& f) {
  for (auto& l : lanes_) {
    if (lost_ && l->spec.vision) {  // GNSS lost: this lane has the camera's fixes instead
      if (l.get() == lanes_.front().get()) ++recorded_fixes_not_used_;
      continue;
    }
    l->pushFix(f);
  }
}

void Session::settle() {
  while (!pending_fixes_.empty()) {
    deliverFix(pending_fixes_.front());
    pending_fixes_.pop_front();
  }
  if (!vision_) return;
  for (const VisionAid::Ready& r : vision_->drain()) {
    if (!r.offer) continue;
    for (auto& l : lanes_)
      if (l->spec.vision) l->pushFix(r.result.fix);
  }
}

void Session::camera(const CameraFrameInfo& f, const std::optional<ins::NavState>& truth) {
  if (!vision_) return;
  for (auto& l : lanes_)
    if (l->spec.vision) {
      vision_->expose(f, truth, priorOf(l->engine->navigator()), lost_);
      return;
    }
}

void Session::collectVision(Time now) {
  if (!vision_) return;
  for (const VisionAid::Ready& r : vision_->collect(now)) {
    if (!r.offer) continue;
    for (auto& l : lanes_)
      if (l->spec.vision) l->pushFix(r.result.fix);
  }
}

Result<void> Session::setCalibrating(bool on, Time t) {
  if (on && !calibration_) calibration_.emplace(t, Time::fromSeconds(1e9), o_.calibration_fit);
  const bool was = calibrating_;
  calibrating_ = on;
  if (was && !on && calibration_ && !calibration_->done()) return fitCalibration();
  return {};
}

Result<void> Session::fitCalibration() {
  // The segment's samples with the navigator's final positions at their
  // times (the in-order ones, whatever the arrival of late fixes).
  settle();
  lanes_.front()->engine->flush();
  std::size_t k = 0;
  for (const CalibrationSample& c : calib_samples_) {
    while (k + 1 < calib_positions_.size() && !(c.t < calib_positions_[k + 1].first)) ++k;
    const geo::Lla p = calib_positions_.empty() || c.t < calib_positions_[k].first
                           ? lanes_.front()->last_final->state.lla
                           : calib_positions_[k].second;
    calibration_->add(c.t, c.B_b_nT, c.scalar_nT, p);
  }
  calib_samples_.clear();
  calib_positions_.clear();
  auto r = calibration_->finish(*o_.field, o_.year, *o_.maps);
  calibrating_ = false;
  if (!r) return Error{"Tolles-Lawson fit on the calibration segment: " + r.error().message};
  fit_ = TlFitSummary{r->fit, r->level_offset_nT};
  const Time period = Time::fromSeconds(1.0 / o_.calibration_fit.band.fs_Hz);
  for (auto& l : lanes_) {
    if (!l->spec.mag) continue;
    if (auto ok = l->engine->setCompensation(o_.calibration_fit.model, r->fit.coef, period, false); !ok)
      return Error{"Tolles-Lawson coefficients of the calibration segment: " + ok.error().message};
    l->engine->setMagBias(r->level_offset_nT);
  }
  return {};
}

Result<RunResult> Session::finish() {
  settle();
  if (vision_ && !vision_->frameError().empty()) return Error{vision_->frameError()};
  if (vision_)
    if (auto r = vision_->finishLog(); !r) return r.error();
  RunResult res;
  for (auto& l : lanes_) {
    l->engine->flush();
    if (l->out) {
      if (auto r = l->out->finish(); !r) return r.error();
      l->result.solutions = l->out->solutions();
    }
    l->result.accounting = l->engine->accounting();
    if (l->crlb_n) l->result.crlb_drms_m = std::sqrt(l->crlb_sum2 / static_cast<double>(l->crlb_n));
    res.lanes.push_back(l->result);
  }
  res.loss_s = lost_ ? loss_t_.seconds() : kNan;
  res.evaluated_from_s = o_.schedule.evaluate_from ? o_.schedule.evaluate_from->seconds() : res.loss_s;
  res.tolles_lawson = fit_;
  if (vision_) {
    res.vision = vision_->stats();
    res.landmark_tiles = vision_->landmarkTiles();
  }
  res.recorded_fixes_not_used = recorded_fixes_not_used_;
  res.imu_rate_Hz = 1.0 / o_.engine.imu_period_s;
  return res;
}

}  // namespace magvis::session
