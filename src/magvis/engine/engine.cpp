#include "magvis/engine/engine.hpp"

#include <cmath>

namespace magvis::engine {

const char* toString(Sensor s) {
  switch (s) {
    case Sensor::kImu: return "imu";
    case Sensor::kScalarMag: return "scalar_mag";
    case Sensor::kVectorMag: return "vector_mag";
    case Sensor::kBaro: return "baro";
    case Sensor::kPositionFix: return "position_fix";
    case Sensor::kInsSolution: return "ins_solution";
    case Sensor::kCount: break;
  }
  return "?";
}

const char* toString(Outcome o) {
  switch (o) {
    case Outcome::kFused: return "fused";
    case Outcome::kNonFinite: return "non_finite";
    case Outcome::kTimeReversal: return "time_reversal";
    case Outcome::kGate: return "chi2_gate";
    case Outcome::kOffMap: return "off_map";
    case Outcome::kNotCompensated: return "not_compensated";
    case Outcome::kDisabled: return "disabled";
    case Outcome::kNumerical: return "numerical";
    case Outcome::kCount: break;
  }
  return "?";
}

std::uint64_t Accounting::total(Sensor s) const {
  std::uint64_t n = 0;
  for (std::uint64_t c : counts[static_cast<std::size_t>(s)]) n += c;
  return n;
}

Engine::Engine(const ins::NavState& initial, const EngineOptions& o, std::shared_ptr<const mag::MapStack> maps,
               std::shared_ptr<const mag::MainField> main_field)
    : o_(o), nav_(initial, o.navigator, std::move(maps), std::move(main_field)), last_mag_update_(initial.t) {}

Result<void> Engine::setCompensation(const mag::TlModel& model, const VecX& coef, Time period, bool use_scalar_as_bt) {
  auto c = mag::TlCompensator::create(model, coef, period, use_scalar_as_bt);
  if (!c) return c.error();
  tl_.emplace(std::move(*c));
  return {};
}

void Engine::setAids(bool use_mag, bool use_fixes, bool use_baro) {
  o_.use_mag = use_mag;
  o_.use_fixes = use_fixes;
  o_.use_baro = use_baro;
}

bool Engine::inOrder(Sensor s, Time t) {
  auto& last = last_t_[static_cast<std::size_t>(s)];
  if (last && t <= *last) {
    count(s, Outcome::kTimeReversal);
    return false;
  }
  last = t;
  return true;
}

Outcome Engine::outcomeOf(const filter::UpdateReport& r) const {
  if (r.accepted) return Outcome::kFused;
  if (r.reason == filter::RejectReason::kGate) return Outcome::kGate;
  return Outcome::kNumerical;
}

void Engine::push(const Sample& s) {
  std::visit(
      [this](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, ImuSample>) imu(x);
        if constexpr (std::is_same_v<T, ScalarMagSample>) scalar(x);
        if constexpr (std::is_same_v<T, VectorMagSample>) vector(x);
        if constexpr (std::is_same_v<T, BaroSample>) baro(x);
        if constexpr (std::is_same_v<T, PositionFix>) fix(x);
        if constexpr (std::is_same_v<T, InsSolutionSample>) externalIns(x);
      },
      s);
}

void Engine::imu(const ImuSample& s) {
  if (!s.dtheta_b.allFinite() || !s.dv_b.allFinite() || !(s.dt.nanoseconds() > 0)) {
    count(Sensor::kImu, Outcome::kNonFinite);
    return;
  }
  const auto& last = last_t_[static_cast<std::size_t>(Sensor::kImu)];
  const bool gap = last && (s.t - *last).seconds() > 1.5 * o_.imu_period_s;
  if (!inOrder(Sensor::kImu, s.t)) return;
  if (nav_.openLoop()) {
    count(Sensor::kImu, Outcome::kDisabled);
    return;
  }
  health_ &= ~static_cast<std::uint32_t>(kHealthImuGap);
  if (gap) {
    // The interval before this sample's own is missing: coast over it on the
    // held rates (covariance grown for them), then integrate the sample.
    health_ |= kHealthImuGap;
    const Time start = s.t - s.dt;
    acc_.imu_gap_s += (start - nav_.state().t).seconds();
    ++acc_.imu_gaps;
    nav_.bridge(start);
  }
  nav_.imu(s);
  count(Sensor::kImu, Outcome::kFused);
  emitSolution(s.t);
}

void Engine::externalIns(const InsSolutionSample& s) {
  if (!std::isfinite(s.lat_rad) || !std::isfinite(s.lon_rad) || !std::isfinite(s.h_m) || !s.v_eb_n.allFinite() ||
      !s.q_n_b.coeffs().allFinite() || !s.f_ib_n.allFinite()) {
    count(Sensor::kInsSolution, Outcome::kNonFinite);
    return;
  }
  if (!inOrder(Sensor::kInsSolution, s.t)) return;
  if (!nav_.openLoop()) {
    count(Sensor::kInsSolution, Outcome::kDisabled);
    return;
  }
  nav_.externalIns(s);
  count(Sensor::kInsSolution, Outcome::kFused);
  emitSolution(s.t);
}

void Engine::emitSolution(Time t) {
  if ((t - last_mag_update_).seconds() > o_.mag_timeout_s)
    health_ |= kHealthMagTimeout;
  else
    health_ &= ~static_cast<std::uint32_t>(kHealthMagTimeout);
  if (on_solution_) {
    Solution sol;
    sol.t = t;
    sol.state = nav_.state();
    sol.sigma = nav_.sigma();
    sol.health = health_;
    sol.mag_bias_nT = nav_.magBias();
    on_solution_(sol);
  }
}

void Engine::vector(const VectorMagSample& s) {
  if (!s.B_b_nT.allFinite()) {
    count(Sensor::kVectorMag, Outcome::kNonFinite);
    return;
  }
  if (!inOrder(Sensor::kVectorMag, s.t)) return;
  if (!tl_) {
    count(Sensor::kVectorMag, Outcome::kDisabled);
    return;
  }
  if (pending_vector_) count(Sensor::kVectorMag, Outcome::kNotCompensated);  // its scalar never came
  pending_vector_ = s;
  pairMag();
}

void Engine::scalar(const ScalarMagSample& s) {
  if (!std::isfinite(s.value_nT)) {
    count(Sensor::kScalarMag, Outcome::kNonFinite);
    return;
  }
  if (!inOrder(Sensor::kScalarMag, s.t)) return;
  if (!o_.use_mag) {
    count(Sensor::kScalarMag, Outcome::kDisabled);
    return;
  }
  if (!tl_) {
    fuseMag(s.t, s.value_nT);
    return;
  }
  if (pending_scalar_) count(Sensor::kScalarMag, Outcome::kNotCompensated);  // its vector never came
  pending_scalar_ = s;
  pairMag();
}

// A scalar and a vector sample of the same time, in either order, are
// compensated together; an unmatched older one is rejected.
void Engine::pairMag() {
  if (!pending_scalar_ || !pending_vector_) return;
  if (pending_scalar_->t != pending_vector_->t) {
    const bool scalar_older = pending_scalar_->t < pending_vector_->t;
    count(scalar_older ? Sensor::kScalarMag : Sensor::kVectorMag, Outcome::kNotCompensated);
    if (scalar_older)
      pending_scalar_.reset();
    else
      pending_vector_.reset();
    return;
  }
  const auto out = tl_->push(pending_scalar_->t, pending_vector_->B_b_nT, pending_scalar_->value_nT);
  count(Sensor::kVectorMag, Outcome::kFused);
  const Time t = pending_scalar_->t;
  pending_scalar_.reset();
  pending_vector_.reset();
  if (!out) {
    count(Sensor::kScalarMag, Outcome::kNotCompensated);
    return;
  }
  fuseMag(t, out->compensated_nT);
}

void Engine::fuseMag(Time t, double compensated_nT) {
  last_mag_ = nav_.scalarMag(compensated_nT);
  if (nav_.lastOffMap()) {
    health_ |= kHealthOffMap;
    count(Sensor::kScalarMag, Outcome::kOffMap);
    return;
  }
  health_ &= ~static_cast<std::uint32_t>(kHealthOffMap);
  const Outcome o = outcomeOf(last_mag_);
  if (o == Outcome::kFused) last_mag_update_ = t;
  count(Sensor::kScalarMag, o);
  if (on_mag_) on_mag_(t, last_mag_);
}

void Engine::baro(const BaroSample& s) {
  if (!std::isfinite(s.alt_m)) {
    count(Sensor::kBaro, Outcome::kNonFinite);
    return;
  }
  if (!inOrder(Sensor::kBaro, s.t)) return;
  if (!o_.use_baro) {
    count(Sensor::kBaro, Outcome::kDisabled);
    return;
  }
  count(Sensor::kBaro, outcomeOf(nav_.baro(s)));
}

void Engine::fix(const PositionFix& s) {
  if (!std::isfinite(s.lat_rad) || !std::isfinite(s.lon_rad) || !std::isfinite(s.h_m) || !s.cov_ned_m2.allFinite()) {
    count(Sensor::kPositionFix, Outcome::kNonFinite);
    return;
  }
  if (!inOrder(Sensor::kPositionFix, s.t)) return;
  if (!o_.use_fixes) {
    count(Sensor::kPositionFix, Outcome::kDisabled);
    return;
  }
  count(Sensor::kPositionFix, outcomeOf(nav_.fix(s)));
}

}  // namespace magvis::engine
