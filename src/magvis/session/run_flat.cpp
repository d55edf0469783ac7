// Open-loop navigation of MagNav.jl / SGL flat flights (run_flat.hpp).
#include "magvis/session/run_flat.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/core/format.hpp"
#include "magvis/engine/crlb.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/filter/magnav_ekf.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/ins/magnav_compat.hpp"
#include "magvis/ins/nav_error.hpp"
#include "magvis/config/filter_config.hpp"
#include "magvis/io/flat_ins.hpp"
#include "magvis/io/flat_table.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/eval/run_evaluation.hpp"
#include "magvis/io/map_grid_csv.hpp"
#include "magvis/session/flight_setup.hpp"
#include "magvis/session/run_output.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

constexpr double kFlatMagNoise_nT = 0.4;  // the open-loop magnetometer 1σ on flat files [nT]

namespace {

filter::magnav::NavPoint navPoint(const InsSolutionSample& e) {
  filter::magnav::NavPoint p;
  p.lat_rad = e.lat_rad;
  p.lon_rad = e.lon_rad;
  p.alt_m = e.h_m;
  p.v_n = e.v_eb_n;
  p.f_n = e.f_ib_n;
  p.C_n_b = e.q_n_b.toRotationMatrix();
  return p;
}

bool finite(const InsSolutionSample& s) {
  return std::isfinite(s.lat_rad) && std::isfinite(s.lon_rad) && std::isfinite(s.h_m) && s.v_eb_n.allFinite() &&
         s.q_n_b.coeffs().allFinite() && s.f_ib_n.allFinite();
}

void count(engine::Accounting& a, engine::Sensor s, engine::Outcome o) {
  ++a.counts[static_cast<std::size_t>(s)][static_cast<std::size_t>(o)];
}

Vec2 sigmas(const Mat2& P) { return P.diagonal().cwiseSqrt(); }
Vec2 nanPair() { return Vec2::Constant(std::numeric_limits<double>::quiet_NaN()); }

// What both modes produce.
struct FlatResult {
  eval::RunEvaluation ev{9};
  eval::HorizontalErrors ins_errors;
  engine::Accounting acc;
  double crlb_sum2 = 0.0;
  std::size_t crlb_n = 0;
  double crlbDrms() const {
    return crlb_n ? std::sqrt(crlb_sum2 / static_cast<double>(crlb_n)) : std::numeric_limits<double>::quiet_NaN();
  }
};

}  // namespace

Result<RunResult> runFlatFlight(const FlatRunOptions& a) {
  RunResult rr;
  rr.source = a.flight;
  rr.from_file = true;
  std::vector<std::string>& notes = rr.notes;
  if (a.mode != "open" && a.mode != "magnav")
    return Error{"--mode " + a.mode + ": a flat file has no raw IMU samples; use open or magnav"};
  if (a.mode == "magnav" && (!a.config.empty() || !a.imu_grade.empty()))
    return Error{"--config and --imu-grade set magvis's filter; --mode magnav runs MagNav.jl's with its own defaults"};
  // Which core field: a dataset in the file, the WMM, or none (the data are an anomaly).
  io::FlatInsOptions fo;
  fo.mag = a.mag;
  fo.diurnal = a.diurnal;
  fo.baro = a.no_baro ? "" : "baro";
  std::string core = a.core;
  if (core == "auto") {
    auto t = io::FlatTable::open(a.flight);
    if (!t) return Error{t.error().message};
    core = t->has("igrf") ? "igrf" : "wmm";
  }
  const bool wmm = core == "wmm";
  if (!wmm && core != "none") fo.core = core;
  auto fl = io::readFlatInsFlight(a.flight, fo);
  if (!fl) return Error{fl.error().message};
  const io::FlatInsFlight& f = *fl;

  // Map: any map file io::readMap reads (the /map of a magvis-flight file among them).
  if (a.map.empty()) return Error{a.flight + ": a flat flight carries no map: give --map"};
  auto map = io::readMap(a.map);
  if (!map) return Error{map.error().message};
  double hi = map->grid().alt_m;
  for (const auto& s : f.ins)
    if (std::isfinite(s.h_m)) hi = std::max(hi, s.h_m);
  auto stack = mapStackFor(*map, hi, format("the highest INS height and the map's, %g m", hi));
  if (!stack) return Error{a.map + ": " + stack.error().message};
  const auto maps = std::make_shared<const mag::MapStack>(std::move(*stack));

  std::shared_ptr<mag::MainField> field;
  if (wmm) {
    if (a.year < 0.0) return Error{"the core field is computed with the WMM: give --year (or --core DATASET / none)"};
    auto m = mag::MainField::load("wmm2025");
    if (!m) return Error{"main field: " + m.error().message};
    field = std::make_shared<mag::MainField>(std::move(*m));
  } else {
    field = std::make_shared<mag::MainField>(mag::MainField::dipoleFallback());  // not used: the input is an anomaly
  }

  notes.push_back(format("flight        %s: %zu rows at %.4g Hz, %s", a.flight.c_str(), f.ins.size(), 1.0 / f.period_s,
                         a.mode == "open" ? "open loop on the INS solution (magvis filter)"
                                          : "open loop on the INS solution (MagnavCompat: MagNav.jl's 18-state EKF)"));
  for (const std::string& n : f.notes) notes.push_back("              " + n);
  notes.push_back(std::string("core field    ") + (wmm ? field->description() + " at the corrected position"
                                                   : core == "none" ? "none (the data are an anomaly)"
                                                                    : ("dataset " + core).c_str()));
  rr.map_source = a.map;
  rr.main_field = wmm ? field->description() : "none";

  ::mkdir(a.out.c_str(), 0755);
  if (auto r = clearRunOutputs(a.out); !r) return r.error();
  const auto every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / f.period_s)));
  auto output = RunOutput::create(a.out, 1, every);
  if (!output) return output.error();
  if (auto r = io::writeMapGridCsv(a.out + "/map.csv", maps->levels().front()); !r) return r.error();
  RunOutput& out = **output;

  FlatResult res;
  const bool full_truth = !f.truth.empty() && f.truth_has_velocity && f.truth_has_attitude;
  // NEES over position, velocity and tilt with a full truth in magvis's own
  // filter; over the horizontal position otherwise and in MagnavCompat (whose
  // tilt states follow MagNav.jl's definitions).
  res.ev = eval::RunEvaluation(full_truth && a.mode == "open" ? 9 : 2);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t rows_done = f.ins.size();  // fewer when stopped
  const auto stopAt = [&](std::size_t i) {
    if (!a.stop || i % 1024 != 0 || !a.stop()) return false;
    rows_done = i;
    return true;
  };
  const auto progressAt = [&](std::size_t i) {
    if (a.progress && (i % 4096 == 0 || i + 1 == f.ins.size()))
      a.progress(static_cast<double>(i + 1) / static_cast<double>(f.ins.size()));
  };

  if (a.mode == "open") {
    engine::EngineOptions o;
    o.navigator.imu = ins::navigation();
    // Flat files (recorded flights, MagNav.jl/SGL): a compensation and a map
    // of unknown quality, and an external INS the error model only
    // approximates: 0.4 nT unless the configuration or --mag-noise says
    // otherwise (1200 s of the ideal flight exported, open loop: 17.2 m at 0.4 nT,
    // 37.6 m at the closed loop's 0.1 nT).
    o.navigator.mag_noise_nT = kFlatMagNoise_nT;
    if (!a.config.empty())
      if (auto r = config::readFilterConfig(a.config, o.navigator); !r) return Error{r.error().message};
    o.navigator.loop = engine::Loop::kOpen;
    if (!a.imu_grade.empty()) {
      auto g = ins::gradePreset(a.imu_grade);
      if (!g) return Error{"--imu-grade '" + a.imu_grade + "': expected one of " + ins::kGradeNames};
      o.navigator.imu = *g;
    }
    o.navigator.year = a.year;
    o.navigator.mag_is_anomaly = !wmm;
    if (a.mag_noise_nT > 0.0) o.navigator.mag_noise_nT = a.mag_noise_nT;
    o.imu_period_s = f.period_s;
    std::size_t first = 0;
    while (first < f.ins.size() && !finite(f.ins[first])) ++first;
    if (first == f.ins.size()) return Error{a.flight + ": no row has a finite INS solution"};
    engine::Engine e(engine::toNavState(f.ins[first]), o, maps, field);
    e.setAids(!a.no_mag, false, f.baro_m.has_value());
    e.onFinal([&out](const engine::Solution& x) { out.solution(x); });
    e.onFinalUpdate([&out, &res](const engine::AidReport& r) {
      out.update(r);
      if (r.sensor == engine::Sensor::kScalarMag && r.reachedFilter()) {
        res.ev.nis.add(r.update.nis);
        if (r.update.accepted) res.ev.nis_accepted.add(r.update.nis);
      }
    });
    std::optional<engine::Crlb> crlb;
    if (full_truth) crlb.emplace(o.navigator, maps);
    for (std::size_t i = 0; i < f.ins.size(); ++i) {
      if (stopAt(i)) break;
      progressAt(i);
      const Time t = f.ins[i].t;
      e.push(f.ins[i]);
      if (crlb && i > 0 && f.truth[i].t > f.truth[i - 1].t && f.truth[i].f_ib_b.allFinite())
        crlb->truth(f.truth[i], (f.truth[i].t - f.truth[i - 1].t).seconds());
      if (f.baro_m) {
        e.push(BaroSample{t, (*f.baro_m)[static_cast<Eigen::Index>(i)]});
        if (crlb) crlb->baro();
      }
      if (!a.no_mag) {
        ScalarMagSample m;
        m.t = t;
        m.value_nT = f.mag_nT[static_cast<Eigen::Index>(i)];
        e.push(m);
        if (crlb && std::isfinite(m.value_nT)) crlb->magnetometer();
      }
      if (f.truth.empty() || !finite(f.ins[i])) continue;
      const engine::Navigator& nav = e.navigator();
      const Mat2 cr = crlb ? Mat2(crlb->P().topLeftCorner<2, 2>()) : Mat2::Zero();
      const ins::NavError ie = ins::navError(eval::truthState(f.truth[i]), engine::toNavState(f.ins[i]));
      res.ins_errors.add(ie.dp_n.x(), ie.dp_n.y());
      out.truth(f.truth[i], nav.state(), sigmas(nav.P().topLeftCorner<2, 2>()), crlb ? sigmas(cr) : nanPair(),
                ie.horizontal());
      res.ev.add(f.truth[i], nav.state(), nav.P().topLeftCorner<9, 9>());
      if (crlb) {
        res.crlb_sum2 += cr.trace();
        ++res.crlb_n;
      }
    }
    e.flush();
    res.acc = e.accounting();
  } else {
    namespace mn = filter::magnav;
    mn::EkfOptions eo;
    const double sigma = a.mag_noise_nT > 0.0 ? a.mag_noise_nT : 1.0;  // MagNav.jl's meas_var = 1 nT²
    eo.R_nT2 = sigma * sigma;
    eo.dt_s = f.period_s;
    // MagNav.jl's measurement is a 2-D map at the flight altitude (its map
    // cache picks the upward-continued level nearest the altitude): here the
    // stack level nearest the INS altitude, 100 m apart.
    const auto levelAt = [&](double h_m) {
      const mag::Map* level = &maps->levels().front();
      for (const mag::Map& l : maps->levels())
        if (std::abs(l.grid().alt_m - h_m) < std::abs(level->grid().alt_m - h_m)) level = &l;
      return level;
    };
    notes.push_back(
        format("MagnavCompat  2-D map level nearest the INS altitude (levels every 100 m), dt %.4g s, R %.3g nT^2",
               eo.dt_s, eo.R_nT2));
    std::size_t first = 0;
    while (first < f.ins.size() && !finite(f.ins[first])) ++first;
    if (first == f.ins.size()) return Error{a.flight + ": no row has a finite INS solution"};
    const mn::StateCov P0 = mn::magnavP0(f.ins[first].lat_rad);
    const mn::StateCov Qd = mn::StateCov(ins::magnav::magnavQd(mn::kNumStates, eo.dt_s));
    mn::OpenLoopEkf kf(P0, Qd, eo);
    std::optional<mn::OpenLoopEkf> crlb;
    if (full_truth) crlb.emplace(P0, Qd, eo);
    std::optional<Time> last_t;
    using engine::Outcome;
    using engine::Sensor;
    for (std::size_t i = first; i < f.ins.size(); ++i) {
      if (stopAt(i)) break;
      progressAt(i);
      const InsSolutionSample& s = f.ins[i];
      if (!finite(s)) {
        count(res.acc, Sensor::kInsSolution, Outcome::kNonFinite);
        continue;
      }
      if (last_t && s.t <= *last_t) {
        count(res.acc, Sensor::kInsSolution, Outcome::kTimeReversal);
        continue;
      }
      last_t = s.t;
      count(res.acc, Sensor::kInsSolution, Outcome::kFused);
      const mn::NavPoint p = navPoint(s);
      const double z = f.mag_nT[static_cast<Eigen::Index>(i)];
      const double zc = wmm ? z - field->at(a.year, geo::Lla{p.lat_rad + kf.x()[0], p.lon_rad + kf.x()[1], p.alt_m})
                                      .total_nT
                            : z;
      if (a.no_mag) {
        count(res.acc, Sensor::kScalarMag, Outcome::kDisabled);
      } else if (!std::isfinite(zc)) {
        count(res.acc, Sensor::kScalarMag, Outcome::kNonFinite);
      } else if (kf.update(*levelAt(p.alt_m), p, zc)) {
        count(res.acc, Sensor::kScalarMag, Outcome::kFused);
        filter::UpdateReport r;
        r.accepted = true;
        r.dim = 1;
        r.innovation[0] = kf.residual();
        r.S(0, 0) = kf.innovationVariance();
        r.nis = kf.residual() * kf.residual() / kf.innovationVariance();
        out.update(engine::AidReport{Sensor::kScalarMag, 1, s.t, Outcome::kFused, r});
        res.ev.nis.add(r.nis);
        res.ev.nis_accepted.add(r.nis);
      } else {
        count(res.acc, Sensor::kScalarMag, Outcome::kOffMap);
      }
      // The corrected solution (truth = INS + x) with its σ's in metres.
      const mn::StateVec& x = kf.x();
      const mn::StateCov& P = kf.P();
      const double mlat = geo::metresPerRadianLat(p.lat_rad, p.alt_m),
                   mlon = geo::metresPerRadianLon(p.lat_rad, p.alt_m);
      engine::Solution sol;
      sol.t = s.t;
      sol.state = engine::toNavState(s);
      sol.state.lla = {p.lat_rad + x[0], p.lon_rad + x[1], p.alt_m + x[2]};
      sol.state.v_eb_n += x.segment<3>(3);
      sol.sigma.setZero();
      sol.sigma[0] = std::sqrt(P(0, 0)) * mlat;
      sol.sigma[1] = std::sqrt(P(1, 1)) * mlon;
      sol.sigma[2] = std::sqrt(P(2, 2));
      for (int k = 3; k < 9; ++k) sol.sigma[k] = std::sqrt(P(k, k));
      sol.mag_bias_nT = x[17];
      out.solution(sol);
      if (!f.truth.empty()) {
        Mat2 Pne;
        Pne << P(0, 0) * mlat * mlat, P(0, 1) * mlat * mlon, P(1, 0) * mlat * mlon, P(1, 1) * mlon * mlon;
        Mat2 cr = Mat2::Zero();
        if (crlb) {
          const TruthSample& tr = f.truth[i];
          mn::NavPoint tp = p;
          tp.lat_rad = tr.lat_rad;
          tp.lon_rad = tr.lon_rad;
          tp.alt_m = tr.h_m;
          tp.v_n = tr.v_eb_n;
          tp.C_n_b = tr.q_n_b.toRotationMatrix();
          tp.f_n = tp.C_n_b * tr.f_ib_b;
          if (tp.f_n.allFinite()) {
            // MagNav.jl crlb(): updated at the truth with a zero residual (x stays 0,
            // so H = H(0)), then propagated with Φ at the truth.
            const mag::Map& lt = *levelAt(tp.alt_m);
            if (auto z0 = mn::mapMeasurement(lt, tp, crlb->x(), eo.interpolation)) (void)crlb->update(lt, tp, *z0);
          }
          const mn::StateCov& Pc = crlb->P();
          cr << Pc(0, 0) * mlat * mlat, Pc(0, 1) * mlat * mlon, Pc(1, 0) * mlat * mlon, Pc(1, 1) * mlon * mlon;
          res.crlb_sum2 += cr.trace();
          ++res.crlb_n;
          if (tp.f_n.allFinite()) crlb->propagate(tp);
        }
        const ins::NavError ie = ins::navError(eval::truthState(f.truth[i]), engine::toNavState(s));
        res.ins_errors.add(ie.dp_n.x(), ie.dp_n.y());
        out.truth(f.truth[i], sol.state, sigmas(Pne), crlb ? sigmas(cr) : nanPair(), ie.horizontal());
        Mat<9, 9> P9 = Mat<9, 9>::Identity();
        P9.topLeftCorner<2, 2>() = Pne;
        res.ev.add(f.truth[i], sol.state, P9);
      }
      kf.propagate(p);
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (auto r = out.finish(); !r) return r.error();
  const bool stopped = rows_done < f.ins.size();
  if (!stopped && res.acc.count(engine::Sensor::kInsSolution, engine::Outcome::kFused) == 0)
    return Error{a.flight + ": no INS row was fused (" + rejectedText(res.acc, engine::Sensor::kInsSolution) +
                 "): a run that fused none is not a result"};
  rr.complete = !stopped;
  rr.duration_s = rows_done == 0 ? 0.0 : f.ins[rows_done - 1].t.seconds() - f.ins.front().t.seconds() + f.period_s;
  rr.wall_s = wall;
  rr.imu_rate_Hz = 1.0 / f.period_s;
  LaneResult nav;
  nav.name = a.mode == "open" ? "navigator" : "MagnavCompat";
  nav.key = "navigator";
  nav.eval = res.ev;
  nav.accounting = res.acc;
  nav.crlb_drms_m = res.crlbDrms();
  nav.solutions = out.solutions();
  nav.engine_s = wall;
  LaneResult ins;
  ins.name = "INS alone";
  ins.key = "ins_only";
  ins.eval.errors = res.ins_errors;
  rr.lanes = {nav, ins};
  rr.labels = {{"mode", a.mode}, {"convention", io::describe(f.convention)}};
  rr.has_truth = !f.truth.empty();
  return rr;
}

std::string flatText(const RunResult& r) {
  std::string out;
  for (const std::string& n : r.notes) out += n + "\n";
  out += "map           " + r.map_source + "\n";
  const LaneResult& m = r.lanes.front();
  out += format("processed in  %.3f s (%.0fx real time)\n", r.wall_s, r.duration_s / r.wall_s);
  out += accountingText(m.accounting);
  if (r.has_truth)
    out += format("accuracy      DRMS %.2f m, CEP50 %.2f m, CEP95 %.2f m, max %.2f m, final %.2f m, NEES(%d) %.2f\n"
                  "              INS alone DRMS %.2f m; CRLB DRMS %s m\n",
                  m.eval.errors.drms(), m.eval.errors.cep(50), m.eval.errors.cep(95), m.eval.errors.max(),
                  m.eval.errors.final(), m.eval.nees.dof(), m.eval.nees.mean(), r.lanes[1].eval.errors.drms(),
                  csvNumber(m.crlb_drms_m).c_str());
  else
    out += "accuracy      no truth in the file (lat, lon, alt): not evaluated\n";
  return out;
}

}  // namespace magvis::session
