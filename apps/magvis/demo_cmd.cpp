// `magvis demo`: the embedded default scenario end to end. One pass of the
// simulator feeds three navigators in time order:
//   mag + fixes  magnetometer map matching and position fixes (the stand-in
//                for vision fixes over land) once GNSS is lost;
//   mag only     magnetometer map matching only;
//   INS only     no aiding once GNSS is lost (coasting on its last estimates).
// Before GNSS is lost (take-off, climb, calibration box) all three have the
// position fixes as GNSS and the barometer. The Tolles-Lawson coefficients are
// fitted on the calibration box as it ends (the same fit as `magvis
// calibrate`) and applied by the streaming compensator to every later sample.
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "run_eval.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/engine/calibration.hpp"
#include "magvis/engine/crlb.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/eval/metrics.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/ins/nav_error.hpp"
#include "magvis/io/scenario_file.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "subcommands.hpp"

namespace magvis::app {

extern const char* const kDefaultScenarioYaml;  // generated from scenarios/default.yaml

namespace {

namespace c = magvis::constants;

[[noreturn]] void fail(const std::string& msg) { app::fail("demo", msg); }

struct DemoArgs {
  std::string out = "magvis-demo";
  std::string scenario;  // empty: the embedded default
  long long seed = -1;
  double duration_s = -1.0;
  double imu_rate_Hz = 100.0;
};

// The fit options of the in-flight calibration: backward differences, so the
// streaming compensation has no latency.
mag::TlFitOptions calibrationOptions(const sim::Scenario& s) {
  mag::TlFitOptions o;
  o.band.fs_Hz = s.scalar_mag.rate_Hz;
  o.model.derivative = mag::TlDerivative::kBackward;
  return o;
}

// One engine with its evaluation after the GNSS loss.
struct Lane {
  std::string name;
  bool use_mag = false, use_fixes = false;
  std::unique_ptr<engine::Engine> engine;
  RunEvaluation eval;
};

class DemoSink : public sim::SimulationSink {
 public:
  DemoSink(const sim::Scenario& s, const sim::SimulationWorld& w, const ins::NavState& start)
      : s_(s), w_(w) {
    for (std::size_t i = 0; i < s.trajectory.items.size(); ++i)
      if (s.trajectory.items[i].type == sim::PlanItemType::kCalibrationBox) {
        box_item_ = i;
        break;
      }
    engine::EngineOptions o;
    o.navigator.imu = s.imu.errors;
    o.navigator.year = s.year;
    o.navigator.mag_noise_nT = 1.0;
    o.imu_period_s = 1.0 / s.trajectory.rate_Hz;
    auto field = std::make_shared<mag::MainField>(w.main_field);
    const char* names[] = {"mag + fixes", "mag only", "INS only"};
    for (int k = 0; k < 3; ++k) {
      Lane& l = lanes_[k];
      l.name = names[k];
      l.use_mag = k < 2;
      l.use_fixes = k == 0;
      l.engine = std::make_unique<engine::Engine>(start, o, w.maps, field);
      l.engine->setAids(false, true, true);  // GNSS (the fixes) until it is lost; no compensation yet
    }
    crlb_ = std::make_unique<engine::Crlb>(o.navigator, w.maps);
    dt_ = 1.0 / s.trajectory.rate_Hz;
  }

  void imu(const ImuSample& m) override {
    for (Lane& l : lanes_) l.engine->push(m);
  }

  void truth(const TruthSample& t, const Vec3&, const ins::NavState&, std::size_t leg) override {
    const std::size_t item = w_.route.legs[std::min(leg, w_.route.legs.size() - 1)].item;
    if (!lost_ && box_item_ != kNone && item > box_item_) loseGnss(t.t);
    if (t.t.nanoseconds() > 0) crlb_->truth(t, dt_);
    if (!lost_ || t.t.nanoseconds() % 1000000000 != 0) return;
    crlb_sum2_ += crlb_->horizontal() * crlb_->horizontal();
    ++crlb_n_;
    ins::NavState tr;
    tr.t = t.t;
    tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
    tr.v_eb_n = t.v_eb_n;
    tr.q_n_b = t.q_n_b;
    for (Lane& l : lanes_) l.eval.add(t, l.engine->navigator());
    if (csv_) {
      const engine::Navigator& nav = lanes_[0].engine->navigator();
      const ins::NavState& x = nav.state();
      const Vec3 eul = geo::dcmToEuler(x.C_n_b()) * c::kRadToDeg;
      const filter::StateVec sd = nav.sigma();
      const ins::NavError e = ins::navError(tr, x);
      *csv_ << t.t.seconds() << ',' << x.lla.lat_rad * c::kRadToDeg << ',' << x.lla.lon_rad * c::kRadToDeg << ','
            << x.lla.h_m << ',' << x.v_eb_n.x() << ',' << x.v_eb_n.y() << ',' << x.v_eb_n.z() << ',' << eul.x() << ','
            << eul.y() << ',' << eul.z() << ',' << sd[0] << ',' << sd[1] << ',' << sd[2] << ',' << e.dp_n.x() << ','
            << e.dp_n.y() << ',' << e.dp_n.z() << ',' << nav.magBias() << '\n';
    }
  }

  void baro(const BaroSample& b, double, double) override {
    for (Lane& l : lanes_) l.engine->push(b);
    crlb_->baro();
  }

  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms&) override {
    last_scalar_ = s.value_nT;
    for (Lane& l : lanes_) {
      const std::uint64_t before = l.engine->accounting().count(engine::Sensor::kScalarMag, engine::Outcome::kFused) +
                                   l.engine->accounting().count(engine::Sensor::kScalarMag, engine::Outcome::kGate);
      l.engine->push(s);
      pending_nis_[&l - lanes_] = before;
    }
  }

  void vectorMag(const VectorMagSample& v, const Vec3&, const Vec3&) override {
    if (!lost_ && in_box_) calibration_.add(v.t, v.B_b_nT, last_scalar_, lanes_[0].engine->navigator().state().lla);
    if (lost_ && fit_error_.empty()) crlb_->magnetometer();
    for (Lane& l : lanes_) {
      l.engine->push(v);
      const auto& a = l.engine->accounting();
      const std::uint64_t now =
          a.count(engine::Sensor::kScalarMag, engine::Outcome::kFused) + a.count(engine::Sensor::kScalarMag, engine::Outcome::kGate);
      if (now > pending_nis_[&l - lanes_]) l.eval.nis.add(l.engine->lastMagReport().nis);
    }
  }

  void fix(const PositionFix& f) override {
    for (Lane& l : lanes_) l.engine->push(f);
    if (!lost_) crlb_->positionFix(f.cov_ned_m2);
  }
  /// The bound on the mag-only lane's horizontal DRMS after the GNSS loss.
  double crlbDrms() const { return crlb_n_ ? std::sqrt(crlb_sum2_ / static_cast<double>(crlb_n_)) : std::nan(""); }

  void markBox(bool in) { in_box_ = in; }
  void setCsv(std::ofstream* csv) { csv_ = csv; }
  const Lane& lane(int k) const { return lanes_[k]; }
  bool lost() const { return lost_; }
  Time lossTime() const { return loss_t_; }
  const mag::TlFit& fit() const { return fit_; }
  double level() const { return level_; }
  const std::string& fitError() const { return fit_error_; }
  std::size_t boxItem() const { return box_item_; }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);

  void loseGnss(Time t) {
    lost_ = true;
    loss_t_ = t;
    for (Lane& l : lanes_) l.engine->setAids(l.use_mag, l.use_fixes, true);
    auto r = calibration_.finish(w_.main_field, s_.year, *w_.maps);
    if (!r) {
      fit_error_ = r.error().message;
      return;
    }
    fit_ = r->fit;
    level_ = r->level_offset_nT;
    const mag::TlFitOptions& o = calibration_.options();
    for (Lane& l : lanes_)
      if (l.use_mag) {
        if (auto ok = l.engine->setCompensation(o.model, fit_.coef, Time::fromSeconds(1.0 / s_.scalar_mag.rate_Hz), false);
            !ok)
          fit_error_ = ok.error().message;
        l.engine->setMagBias(level_);
      }
  }

  const sim::Scenario& s_;
  const sim::SimulationWorld& w_;
  Lane lanes_[3];
  std::uint64_t pending_nis_[3] = {0, 0, 0};
  std::size_t box_item_ = kNone;
  bool in_box_ = false, lost_ = false;
  Time loss_t_;
  engine::InFlightCalibration calibration_{Time::fromSeconds(0.0), Time::fromSeconds(1e9), calibrationOptions(s_)};
  double last_scalar_ = 0.0, level_ = 0.0;
  mag::TlFit fit_;
  std::string fit_error_;
  std::ofstream* csv_ = nullptr;
  std::unique_ptr<engine::Crlb> crlb_;
  double dt_ = 0.01, crlb_sum2_ = 0.0;
  std::size_t crlb_n_ = 0;
};

// The box flag follows the truth's plan item (set from the truth callback's leg).
class BoxTracker : public sim::SimulationSink {
 public:
  BoxTracker(DemoSink& d, const sim::SimulationWorld& w) : d_(d), w_(w) {}
  void imu(const ImuSample& m) override { d_.imu(m); }
  void truth(const TruthSample& t, const Vec3& e, const ins::NavState& i, std::size_t leg) override {
    const std::size_t item = w_.route.legs[std::min(leg, w_.route.legs.size() - 1)].item;
    d_.markBox(item == d_.boxItem());
    d_.truth(t, e, i, leg);
  }
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& t) override { d_.scalarMag(s, t); }
  void vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) override { d_.vectorMag(s, e, a); }
  void baro(const BaroSample& s, double t, double b) override { d_.baro(s, t, b); }
  void fix(const PositionFix& f) override { d_.fix(f); }

 private:
  DemoSink& d_;
  const sim::SimulationWorld& w_;
};

std::string laneJson(const Lane& l, const char* indent) {
  return evaluationJson(l.eval, l.engine->accounting(), indent);
}

std::string num(double v) { return jsonNumber(v); }

void run(const DemoArgs& a) {
  auto sc = a.scenario.empty() ? io::parseScenario(kDefaultScenarioYaml, "scenarios/default.yaml (embedded)")
                               : io::readScenario(a.scenario);
  if (!sc) fail(sc.error().message);
  sim::Scenario s = *sc;
  if (a.seed >= 0) s.seed = static_cast<std::uint64_t>(a.seed);
  if (a.duration_s >= 0.0) s.duration_s = a.duration_s;
  s.trajectory.rate_Hz = a.imu_rate_Hz;
  s.truth_rate_Hz = std::min(s.truth_rate_Hz, a.imu_rate_Hz);

  auto map = mag::synthesizeMap(s.map.synthetic);
  if (!map) fail("map: " + map.error().message);
  std::string warning;
  auto field = mag::loadMainField(s.main_field, &warning);
  if (!field) fail("main_field: " + field.error().message);
  if (!warning.empty()) std::fprintf(stderr, "magvis demo: warning: %s\n", warning.c_str());
  auto world = sim::buildWorld(s, *map, *field, "synthetic");
  if (!world) fail(world.error().message);

  ::mkdir(a.out.c_str(), 0755);
  std::ofstream csv(a.out + "/solution.csv");
  if (!csv) fail(a.out + "/solution.csv: cannot open for writing");
  csv.precision(10);
  csv << "t_s,lat_deg,lon_deg,h_m,vn,ve,vd,roll_deg,pitch_deg,yaw_deg,sigma_n_m,sigma_e_m,sigma_d_m,err_n_m,err_e_m,"
         "err_d_m,mag_bias_nT\n";

  sim::FlightSynthesizer probe(world->route, s.trajectory);
  DemoSink demo(s, *world, probe.truth());
  demo.setCsv(&csv);
  BoxTracker sink(demo, *world);
  const auto t0 = std::chrono::steady_clock::now();
  int last = -10;
  auto sum = sim::simulate(s, *world, sink, [&](double f) {
    const int pct = static_cast<int>(f * 100.0);
    if (pct >= last + 10) {
      std::fprintf(stderr, "magvis demo: %d %%\n", pct);
      last = pct - pct % 10;
    }
  });
  if (!sum) fail(sum.error().message);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!demo.lost()) fail("the flight ended before the calibration box was completed: no GNSS-denied part to evaluate");
  if (!demo.fitError().empty()) fail("Tolles-Lawson fit on the calibration box: " + demo.fitError());

  const mag::TlFit& fit = demo.fit();
  std::printf("magvis demo: %s, seed %llu, %.0f s of flight (IMU %.0f Hz) in %.1f s of computing (%.0fx real time)\n",
              s.name.c_str(), static_cast<unsigned long long>(s.seed), sum->duration_s, a.imu_rate_Hz, wall,
              sum->duration_s / wall);
  std::printf("calibration box: %zu samples, improvement ratio %.1f (std %.2f -> %.3f nT), condition %.3g, level %.1f nT\n",
              fit.samples, fit.improvement_ratio, fit.std_before_nT, fit.std_after_nT, fit.condition_number_excited,
              demo.level());
  std::printf("GNSS lost at %.1f s; evaluated over the %.0f s after it at 1 Hz\n\n", demo.lossTime().seconds(),
              sum->duration_s - demo.lossTime().seconds());
  std::printf("%-12s %9s %9s %9s %9s %9s %10s %9s\n", "aiding", "DRMS m", "CEP50 m", "CEP95 m", "max m", "final m",
              "NEES(9)", "mag NIS");
  for (int k = 0; k < 3; ++k) {
    const Lane& l = demo.lane(k);
    std::printf("%-12s %9.1f %9.1f %9.1f %9.1f %9.1f %10.2f %9s\n", l.name.c_str(), l.eval.errors.drms(),
                l.eval.errors.cep(50), l.eval.errors.cep(95), l.eval.errors.max(), l.eval.errors.final(),
                l.eval.nees.mean(), l.eval.nis.count() ? num(l.eval.nis.mean()).c_str() : "-");
  }
  const Lane& m = demo.lane(1);
  const engine::Accounting& acc = m.engine->accounting();
  using engine::Outcome;
  using engine::Sensor;
  std::printf("\nmag only: %llu magnetometer samples fused, %llu gated, %llu off the map, %llu before calibration\n",
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kFused)),
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kGate)),
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kOffMap)),
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kDisabled)));
  std::printf("NEES(9) 95 %% interval for the mean: %.2f .. %.2f\n", m.eval.nees.bounds95().first, m.eval.nees.bounds95().second);
  std::printf("mag only: CRLB DRMS %.1f m (the same model at the truth); filter DRMS / CRLB %.2f; free INS / filter %.1f\n",
              demo.crlbDrms(), m.eval.errors.drms() / demo.crlbDrms(), demo.lane(2).eval.errors.drms() / m.eval.errors.drms());

  std::ofstream j(a.out + "/summary.json");
  const Lane& top = demo.lane(0);
  j << "{\n  \"scenario\": \"" << s.name << "\",\n  \"seed\": " << s.seed << ",\n  \"aiding\": \"mag + fixes\",\n"
    << laneJson(top, "  ") << ",\n  \"ins_drms_m\": " << num(demo.lane(2).eval.errors.drms())
    << ",\n  \"crlb_drms_m\": null,\n  \"crlb_note\": \"the CRLB is computed for the mag-only lane: mag_only.crlb_drms_m\",\n  \"duration_s\": " << num(sum->duration_s)
    << ",\n  \"evaluated_from_s\": " << num(demo.lossTime().seconds()) << ",\n  \"wall_s\": " << num(wall)
    << ",\n  \"realtime_factor\": " << num(sum->duration_s / wall) << ",\n  \"tolles_lawson\": {\"improvement_ratio\": "
    << num(fit.improvement_ratio) << ", \"std_after_nT\": " << num(fit.std_after_nT) << "},\n  \"mag_only\": {\n"
    << laneJson(m, "    ") << ",\n    \"crlb_drms_m\": " << num(demo.crlbDrms()) << "\n  },\n  \"ins_only\": {\n"
    << laneJson(demo.lane(2), "    ") << "\n  }\n}\n";
  if (!j) fail(a.out + "/summary.json: write failed");
  std::printf("wrote %s/summary.json and %s/solution.csv\n", a.out.c_str(), a.out.c_str());
}

}  // namespace

void addDemo(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "Simulate the embedded default scenario (an hour: climb, Tolles-Lawson calibration box at 3 km, then\n"
      "GNSS-denied survey lines at 300 m) and navigate it three ways: magnetometer + position fixes,\n"
      "magnetometer only, INS only. Prints the accuracy table and writes OUT/summary.json and\n"
      "OUT/solution.csv (the mag + fixes solution at 1 Hz with its errors against the truth).");
  cmd->add_option("-o,--output", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "Another scenario file instead of the embedded default");
  cmd->add_option("--seed", a->seed, "Override the scenario's seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", a->duration_s, "Stop after this many seconds [s]")->check(CLI::NonNegativeNumber);
  cmd->add_option("--imu-rate", a->imu_rate_Hz, "IMU rate of the simulation [Hz] (a multiple of 10)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
