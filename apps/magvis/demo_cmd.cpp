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
#include "magvis/core/constants.hpp"
#include "magvis/engine/navigator.hpp"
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

struct Counts {
  std::uint64_t fused = 0, gated = 0, off_map = 0, other = 0;
  void add(const filter::UpdateReport& r, bool off_map_now) {
    if (r.accepted)
      ++fused;
    else if (off_map_now)
      ++off_map;
    else if (r.reason == filter::RejectReason::kGate)
      ++gated;
    else
      ++other;
  }
};

// One navigator with its evaluation after the GNSS loss.
struct Lane {
  std::string name;
  bool use_mag = false, use_fixes = false;
  std::unique_ptr<engine::Navigator> nav;
  eval::HorizontalErrors errors;
  eval::ChiSquareMean nees{9}, nis{1};
  Counts mag, fix, baro;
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
    engine::NavigatorOptions o;
    o.imu = s.imu.errors;
    o.year = s.year;
    o.mag_noise_nT = 1.0;
    auto field = std::make_shared<mag::MainField>(w.main_field);
    const char* names[] = {"mag + fixes", "mag only", "INS only"};
    for (int k = 0; k < 3; ++k) {
      lanes_[k].name = names[k];
      lanes_[k].use_mag = k < 2;
      lanes_[k].use_fixes = k == 0;
      lanes_[k].nav = std::make_unique<engine::Navigator>(start, o, w.maps, field);
    }
  }

  void imu(const ImuSample& m) override {
    for (Lane& l : lanes_) l.nav->imu(m);
  }

  void truth(const TruthSample& t, const Vec3&, const ins::NavState&, std::size_t leg) override {
    const std::size_t item = w_.route.legs[std::min(leg, w_.route.legs.size() - 1)].item;
    if (!lost_ && box_item_ != kNone && item > box_item_) loseGnss(t.t);
    if (!lost_ || t.t.nanoseconds() % 1000000000 != 0) return;
    ins::NavState tr;
    tr.t = t.t;
    tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
    tr.v_eb_n = t.v_eb_n;
    tr.q_n_b = t.q_n_b;
    for (Lane& l : lanes_) {
      const ins::NavError e = ins::navError(tr, l.nav->state());
      l.errors.add(e.dp_n.x(), e.dp_n.y());
      Vec<9> x;
      x << e.dp_n, e.dv_n, e.psi;
      const Mat<9, 9> P = l.nav->P().topLeftCorner<9, 9>();
      l.nees.add(x.dot(P.ldlt().solve(x)));
    }
    if (csv_) {
      const Lane& l = lanes_[0];
      const ins::NavState& x = l.nav->state();
      const Vec3 eul = geo::dcmToEuler(x.C_n_b()) * c::kRadToDeg;
      const filter::StateVec sd = l.nav->sigma();
      const ins::NavError e = ins::navError(tr, x);
      *csv_ << t.t.seconds() << ',' << x.lla.lat_rad * c::kRadToDeg << ',' << x.lla.lon_rad * c::kRadToDeg << ','
            << x.lla.h_m << ',' << x.v_eb_n.x() << ',' << x.v_eb_n.y() << ',' << x.v_eb_n.z() << ',' << eul.x() << ','
            << eul.y() << ',' << eul.z() << ',' << sd[0] << ',' << sd[1] << ',' << sd[2] << ',' << e.dp_n.x() << ','
            << e.dp_n.y() << ',' << e.dp_n.z() << ',' << l.nav->magBias() << '\n';
    }
  }

  void baro(const BaroSample& b, double, double) override {
    for (Lane& l : lanes_) l.baro.add(l.nav->baro(b), false);
  }

  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms&) override { scalar_ = s; }

  void vectorMag(const VectorMagSample& v, const Vec3&, const Vec3&) override {
    // The scalar sample of the same time arrived just before.
    if (!lost_) {
      if (in_box_) {
        box_t_.push_back(v.t);
        box_flux_.push_back(v.B_b_nT);
        box_scalar_.push_back(scalar_.value_nT);
      }
      return;
    }
    if (!compensator_) return;
    const auto o = compensator_->push(v.t, v.B_b_nT, scalar_.value_nT);
    if (!o) return;
    for (Lane& l : lanes_) {
      if (!l.use_mag) continue;
      const auto r = l.nav->scalarMag(o->compensated_nT);
      l.mag.add(r, l.nav->lastOffMap());
      if (r.accepted || r.reason == filter::RejectReason::kGate) l.nis.add(r.nis);
    }
  }

  void fix(const PositionFix& f) override {
    for (Lane& l : lanes_)
      if (!lost_ || l.use_fixes) l.fix.add(l.nav->fix(f), false);
  }

  void markBox(bool in) { in_box_ = in; }
  void setCsv(std::ofstream* csv) { csv_ = csv; }
  const Lane& lane(int k) const { return lanes_[k]; }
  bool lost() const { return lost_; }
  Time lossTime() const { return loss_t_; }
  const mag::TlFit& fit() const { return fit_; }
  const std::string& fitError() const { return fit_error_; }
  std::size_t boxItem() const { return box_item_; }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);

  void loseGnss(Time t) {
    lost_ = true;
    loss_t_ = t;
    const auto n = static_cast<Eigen::Index>(box_flux_.size());
    VecX x(n), y(n), z(n), m(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      x[i] = box_flux_[k].x();
      y[i] = box_flux_[k].y();
      z[i] = box_flux_[k].z();
      m[i] = box_scalar_[k];
    }
    mag::TlFitOptions o;
    o.band.fs_Hz = s_.scalar_mag.rate_Hz;
    o.model.derivative = mag::TlDerivative::kBackward;  // no latency in the real-time path
    auto fit = mag::fitTollesLawson(x, y, z, m, o);
    if (!fit) {
      fit_error_ = fit.error().message;
      return;
    }
    fit_ = *fit;
    auto comp = mag::TlCompensator::create(o.model, fit->coef, Time::fromSeconds(1.0 / s_.scalar_mag.rate_Hz), false);
    if (comp) compensator_ = std::make_unique<mag::TlCompensator>(std::move(*comp));
  }

  const sim::Scenario& s_;
  const sim::SimulationWorld& w_;
  Lane lanes_[3];
  std::size_t box_item_ = kNone;
  bool in_box_ = false, lost_ = false;
  Time loss_t_;
  ScalarMagSample scalar_;
  std::vector<Time> box_t_;
  std::vector<Vec3> box_flux_;
  std::vector<double> box_scalar_;
  mag::TlFit fit_;
  std::string fit_error_;
  std::unique_ptr<mag::TlCompensator> compensator_;
  std::ofstream* csv_ = nullptr;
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

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string laneJson(const Lane& l, const char* indent) {
  std::ostringstream j;
  const auto nb = l.nees.bounds95();
  j << indent << "\"drms_m\": " << num(l.errors.drms()) << ",\n"
    << indent << "\"cep50_m\": " << num(l.errors.cep(50.0)) << ",\n"
    << indent << "\"cep95_m\": " << num(l.errors.cep(95.0)) << ",\n"
    << indent << "\"max_err_m\": " << num(l.errors.max()) << ",\n"
    << indent << "\"final_err_m\": " << num(l.errors.final()) << ",\n"
    << indent << "\"nees_mean\": " << num(l.nees.mean()) << ",\n"
    << indent << "\"nees_dof\": 9,\n"
    << indent << "\"nees_bounds\": [" << num(nb.first) << ", " << num(nb.second) << "],\n"
    << indent << "\"nis_mean\": " << (l.nis.count() ? num(l.nis.mean()) : "null") << ",\n"
    << indent << "\"samples\": {\"scalar_mag\": {\"fused\": " << l.mag.fused << ", \"rejected\": {\"chi2_gate\": "
    << l.mag.gated << ", \"off_map\": " << l.mag.off_map << ", \"other\": " << l.mag.other
    << "}}, \"position_fix\": {\"fused\": " << l.fix.fused << ", \"rejected\": {\"chi2_gate\": " << l.fix.gated
    << ", \"other\": " << l.fix.other << "}}, \"baro\": {\"fused\": " << l.baro.fused
    << ", \"rejected\": {\"chi2_gate\": " << l.baro.gated << ", \"other\": " << l.baro.other << "}}}";
  return j.str();
}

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
  std::printf("calibration box: %zu samples, improvement ratio %.1f (std %.2f -> %.3f nT), condition %.3g\n",
              fit.samples, fit.improvement_ratio, fit.std_before_nT, fit.std_after_nT, fit.condition_number_excited);
  std::printf("GNSS lost at %.1f s; evaluated over the %.0f s after it at 1 Hz\n\n", demo.lossTime().seconds(),
              sum->duration_s - demo.lossTime().seconds());
  std::printf("%-12s %9s %9s %9s %9s %9s %10s %9s\n", "aiding", "DRMS m", "CEP50 m", "CEP95 m", "max m", "final m",
              "NEES(9)", "mag NIS");
  for (int k = 0; k < 3; ++k) {
    const Lane& l = demo.lane(k);
    std::printf("%-12s %9.1f %9.1f %9.1f %9.1f %9.1f %10.2f %9s\n", l.name.c_str(), l.errors.drms(), l.errors.cep(50),
                l.errors.cep(95), l.errors.max(), l.errors.final(), l.nees.mean(),
                l.nis.count() ? num(l.nis.mean()).c_str() : "-");
  }
  const Lane& m = demo.lane(1);
  std::printf("\nmag only: %llu magnetometer samples fused, %llu gated, %llu off the map\n",
              static_cast<unsigned long long>(m.mag.fused), static_cast<unsigned long long>(m.mag.gated),
              static_cast<unsigned long long>(m.mag.off_map));
  std::printf("NEES(9) 95 %% interval for the mean: %.2f .. %.2f; CRLB: not computed yet\n", m.nees.bounds95().first,
              m.nees.bounds95().second);

  std::ofstream j(a.out + "/summary.json");
  const Lane& top = demo.lane(0);
  j << "{\n  \"scenario\": \"" << s.name << "\",\n  \"seed\": " << s.seed << ",\n  \"aiding\": \"mag + fixes\",\n"
    << laneJson(top, "  ") << ",\n  \"ins_drms_m\": " << num(demo.lane(2).errors.drms())
    << ",\n  \"crlb_drms_m\": null,\n  \"duration_s\": " << num(sum->duration_s)
    << ",\n  \"evaluated_from_s\": " << num(demo.lossTime().seconds()) << ",\n  \"wall_s\": " << num(wall)
    << ",\n  \"realtime_factor\": " << num(sum->duration_s / wall) << ",\n  \"tolles_lawson\": {\"improvement_ratio\": "
    << num(fit.improvement_ratio) << ", \"std_after_nT\": " << num(fit.std_after_nT) << "},\n  \"mag_only\": {\n"
    << laneJson(m, "    ") << "\n  },\n  \"ins_only\": {\n"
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
