// `magvis demo`: the embedded default scenario end to end. One pass of the
// simulator feeds three navigators in time order:
//   mag + vision magnetometer map matching and vision fixes: every camera
//                frame rendered from the truth goes through the vision
//                pipeline (vision::FixEstimator on a FixWorker thread) with the
//                lane's own prior; with --fixes stand-in (or a scenario
//                without a camera) the simulator's position fixes stand in for
//                vision ("mag + fixes");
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
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "report.hpp"
#include "run_eval.hpp"
#include "magvis/core/chi_square.hpp"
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
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "magvis/sim/reference_imagery.hpp"
#include "magvis/vision/fix_worker.hpp"
#include "subcommands.hpp"
#include "vision_eval.hpp"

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
  int runs = 1;
  bool no_report = false;
  double mag_noise_nT = -1.0;  // < 0: the navigator's default
  std::string fixes = "auto";  // auto | vision | stand-in
};

// The fit options of the in-flight calibration: backward differences, so the
// streaming compensation has no latency.
mag::TlFitOptions calibrationOptions(const sim::Scenario& s) {
  mag::TlFitOptions o;
  o.band.fs_Hz = s.scalar_mag.rate_Hz;
  o.model.derivative = mag::TlDerivative::kBackward;
  return o;
}

constexpr int kLanes = 3;
// streamSeed() stream of the initial alignment error (the simulator's streams are 1..7).
constexpr std::uint64_t kStreamInitialError = 100;
const char* const kLaneNames[kLanes] = {"mag + fixes", "mag only", "INS only"};
const char* const kLaneKeys[kLanes] = {"mag_fixes", "mag_only", "ins_only"};
const char* laneName(int k, bool vision) { return k == 0 && vision ? "mag + vision" : kLaneNames[k]; }
const char* laneKey(int k, bool vision) { return k == 0 && vision ? "mag_vision" : kLaneKeys[k]; }

// One engine with its evaluation after the GNSS loss, the CRLB of its aiding
// (none for the INS alone) and, optionally, its output folder.
struct Lane {
  bool use_mag = false, use_fixes = false;
  std::unique_ptr<engine::Engine> engine;
  std::unique_ptr<engine::Crlb> crlb;
  std::unique_ptr<RunOutput> out;
  RunEvaluation eval;
  std::vector<double> nees;  // per evaluated epoch
  double crlb_sum2 = 0.0;
  std::size_t crlb_n = 0;
  std::size_t water_epochs = 0;  // evaluated epochs over water (no position fixes there)
  double water_max_err = 0.0;
  double crlbDrms() const { return crlb_n ? std::sqrt(crlb_sum2 / static_cast<double>(crlb_n)) : std::nan(""); }
};

class DemoSink : public sim::SimulationSink {
 public:
  DemoSink(const sim::Scenario& s, const sim::SimulationWorld& w, const ins::NavState& start, double mag_noise_nT,
           bool vision)
      : s_(s), w_(w) {
    if (vision) setUpVision();
    for (std::size_t i = 0; i < s.trajectory.items.size(); ++i)
      if (s.trajectory.items[i].type == sim::PlanItemType::kCalibrationBox) {
        box_item_ = i;
        break;
      }
    engine::EngineOptions o;
    o.navigator.imu = s.imu.errors;
    o.navigator.year = s.year;
    o.imu_period_s = 1.0 / s.trajectory.rate_Hz;
    if (mag_noise_nT > 0.0) o.navigator.mag_noise_nT = mag_noise_nT;
    auto field = std::make_shared<mag::MainField>(w.main_field);
    for (int k = 0; k < kLanes; ++k) {
      Lane& l = lanes_[k];
      l.use_mag = k < 2;
      l.use_fixes = k == 0;
      l.engine = std::make_unique<engine::Engine>(start, o, w.maps, field);
      l.engine->setAids(false, true, true);  // GNSS (the fixes) until it is lost; no compensation yet
      if (k < 2) l.crlb = std::make_unique<engine::Crlb>(o.navigator, w.maps);
      l.engine->onMagUpdate([this, &l](Time t, const filter::UpdateReport& r) {
        if (lost_) l.eval.nis.add(r.nis);
        if (l.out) l.out->magUpdate(t, r);
      });
    }
    dt_ = 1.0 / s.trajectory.rate_Hz;
  }

  /// Writes lane k's solution, errors and innovations into `dir`.
  Result<void> writeLane(int k, const std::string& dir) {
    ::mkdir(dir.c_str(), 0755);
    const auto every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / dt_)));
    auto o = RunOutput::create(dir, every, 1);  // 10 Hz in both files
    if (!o) return o.error();
    lanes_[k].out = std::move(*o);
    lanes_[k].engine->onSolution([l = &lanes_[k]](const engine::Solution& x) { l->out->solution(x); });
    return writeMapCsv(dir + "/map.csv", w_.maps->levels().front());
  }
  Result<void> finish() {
    for (Lane& l : lanes_)
      if (l.out)
        if (auto r = l.out->finish(); !r) return r;
    return {};
  }

  void imu(const ImuSample& m) override {
    for (Lane& l : lanes_) l.engine->push(m);
  }

  void truth(const TruthSample& t, const Vec3&, const ins::NavState&, std::size_t leg) override {
    const std::size_t item = w_.route.legs[std::min(leg, w_.route.legs.size() - 1)].item;
    in_box_ = item == box_item_;
    if (!lost_ && box_item_ != kNone && item > box_item_) loseGnss(t.t);
    if (t.t.nanoseconds() > 0)
      for (Lane& l : lanes_)
        if (l.crlb) l.crlb->truth(t, dt_);
    if (t.t.nanoseconds() % 1000000000 != 0) return;
    const ins::NavState tr = truthState(t);
    const double ins_err = ins::navError(tr, lanes_[2].engine->navigator().state()).horizontal();
    for (Lane& l : lanes_) {
      const engine::Navigator& nav = l.engine->navigator();
      if (l.out) {
        const Mat2 c = l.crlb ? Mat2(l.crlb->P().topLeftCorner<2, 2>()) : Mat2::Zero();
        l.out->truth(t, nav.state(), nav.P().topLeftCorner<2, 2>(), l.crlb ? &c : nullptr, ins_err);
      }
      if (!lost_) continue;
      const std::size_t before = l.eval.nees.count();
      const double sum_before = l.eval.nees.mean() * static_cast<double>(before);
      l.eval.add(t, nav);
      if (w_.terrain && w_.terrain->at(t.lat_rad, t.lon_rad) == sim::TerrainClass::kWater) {
        ++l.water_epochs;
        l.water_max_err = std::max(l.water_max_err, ins::navError(tr, nav.state()).horizontal());
      }
      l.nees.push_back(l.eval.nees.mean() * static_cast<double>(before + 1) - sum_before);
      if (l.crlb) {
        l.crlb_sum2 += l.crlb->horizontal() * l.crlb->horizontal();
        ++l.crlb_n;
      }
    }
  }

  void baro(const BaroSample& b, double, double) override {
    for (Lane& l : lanes_) {
      l.engine->push(b);
      if (l.crlb) l.crlb->baro();
    }
  }

  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms&) override {
    last_scalar_ = s.value_nT;
    for (Lane& l : lanes_) l.engine->push(s);
  }

  void vectorMag(const VectorMagSample& v, const Vec3&, const Vec3&) override {
    if (!lost_ && in_box_) calibration_.add(v.t, v.B_b_nT, last_scalar_, lanes_[0].engine->navigator().state().lla);
    for (Lane& l : lanes_) {
      l.engine->push(v);
      if (lost_ && l.use_mag && fit_error_.empty() && l.crlb) l.crlb->magnetometer();
    }
  }

  // The camera: render the frame from the truth and run it through the vision
  // pipeline with the mag + vision lane's prior at the exposure time. There is
  // no delayed-measurement path yet, so the replay waits for the fix here and
  // fuses it in time order at its exposure time (the worker's processing time
  // is measured and reported, not simulated).
  void cameraExposure(const CameraFrameInfo& f, const ins::NavState& truth) override {
    if (!worker_) return;
    Lane& l = lanes_[0];
    const vision::PosePrior prior = priorOf(l.engine->navigator());
    const vision::FixResult res =
        locateRendered(*worker_, *w_.camera, truth, f.seq, f.t, prior, vision_, vision_log_);
    // Before the GNSS loss the frames are scored, not fused (GNSS is in use).
    const bool fused = offerFix(*l.engine, res, lost_, vision_);
    if (fused && l.crlb) l.crlb->positionFix(res.fix.cov_ned_m2);
  }

  void fix(const PositionFix& f) override {
    for (int k = 0; k < kLanes; ++k) {
      Lane& l = lanes_[k];
      if (k == 0 && worker_ && lost_) continue;  // GNSS lost: the vision lane has its camera instead
      l.engine->push(f);
      if (l.crlb && (!lost_ || l.use_fixes)) l.crlb->positionFix(f.cov_ned_m2);
    }
  }

  Lane& lane(int k) { return lanes_[k]; }
  const Lane& lane(int k) const { return lanes_[k]; }
  bool lost() const { return lost_; }
  Time lossTime() const { return loss_t_; }
  const mag::TlFit& fit() const { return fit_; }
  double level() const { return level_; }
  const std::string& fitError() const { return fit_error_; }
  bool vision() const { return worker_ != nullptr; }
  Result<void> logVision(const std::string& path) { return vision_log_.open(path); }
  const VisionStats& visionStats() const { return vision_; }
  std::size_t landmarkTiles() const { return landmarks_ ? landmarks_->tilesBuilt() : 0; }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);

  void setUpVision() {
    if (!w_.camera) fail("the scenario's camera was not built (camera.enabled is false)");
    const vision::FixOptions fo;
    landmarks_ = std::make_shared<const vision::LandmarkStore>(w_.camera->reference(), fo.detector);
    worker_ = std::make_unique<vision::FixWorker>(vision::FixEstimator(w_.camera->camera(), landmarks_, fo));
  }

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
  Lane lanes_[kLanes];
  std::size_t box_item_ = kNone;
  bool in_box_ = false, lost_ = false;
  Time loss_t_;
  engine::InFlightCalibration calibration_{Time::fromSeconds(0.0), Time::fromSeconds(1e9), calibrationOptions(s_)};
  double last_scalar_ = 0.0, level_ = 0.0;
  mag::TlFit fit_;
  std::string fit_error_;
  double dt_ = 0.01;
  std::shared_ptr<const vision::LandmarkStore> landmarks_;
  std::unique_ptr<vision::FixWorker> worker_;
  VisionStats vision_;
  VisionLog vision_log_;
};

std::string num(double v) { return jsonNumber(v); }

// The figures of one simulated flight.
struct LaneResult {
  RunEvaluation eval;
  engine::Accounting accounting;
  std::vector<double> nees;
  double crlb_drms = std::nan("");
  std::size_t water_epochs = 0;
  double water_max_err = std::nan("");
};
struct DemoRun {
  std::uint64_t seed = 0;
  double duration_s = 0.0, wall_s = 0.0, loss_s = 0.0, level_nT = 0.0;
  mag::TlFit fit;
  LaneResult lanes[kLanes];
  bool vision = false;
  VisionStats vision_stats;
  std::size_t landmark_tiles = 0;
};

// Simulates and navigates one flight; with `out` non-empty, writes the
// mag + fixes lane into out/ and the mag-only lane into out/mag_only/.
DemoRun runOnce(const sim::Scenario& s, const DemoArgs& a, const std::string& out, bool progress) {
  auto map = mag::synthesizeMap(s.map.synthetic);
  if (!map) fail("map: " + map.error().message);
  std::string warning;
  auto field = mag::loadMainField(s.main_field, &warning);
  if (!field) fail("main_field: " + field.error().message);
  if (!warning.empty() && progress) std::fprintf(stderr, "magvis demo: warning: %s\n", warning.c_str());
  auto world = sim::buildWorld(s, *map, *field, "synthetic");
  if (!world) fail(world.error().message);

  // The navigators start with an alignment error drawn from their own initial
  // covariance (its own seeded stream), as a real INS would: a filter started
  // at the exact truth looks conservative in the states the aiding barely
  // observes (heading) and its NEES says nothing.
  sim::FlightSynthesizer probe(world->route, s.trajectory);
  const engine::NavigatorOptions no;
  std::mt19937_64 rng(sim::streamSeed(s.seed, kStreamInitialError));
  std::normal_distribution<double> n01;
  const auto draw = [&](double sx, double sy, double sz) { return Vec3(sx * n01(rng), sy * n01(rng), sz * n01(rng)); };
  const Vec3 dp = draw(no.init_pos_sigma_m, no.init_pos_sigma_m, no.init_pos_sigma_m);
  const Vec3 dv = draw(no.init_vel_sigma_m_s, no.init_vel_sigma_m_s, no.init_vel_sigma_m_s);
  const Vec3 psi = draw(no.init_tilt_sigma_rad, no.init_tilt_sigma_rad, no.init_heading_sigma_rad);
  const bool vision = a.fixes == "vision" || (a.fixes == "auto" && s.camera.enabled);
  if (vision && !s.camera.enabled) fail("--fixes vision: the scenario has no camera (camera.enabled is false)");
  sim::Scenario flown = s;
  flown.camera.enabled = vision;  // no frames to render when the stand-in fixes are used
  DemoSink demo(flown, *world, ins::perturb(probe.truth(), dp, dv, psi), a.mag_noise_nT, vision);
  if (!out.empty()) {
    ::mkdir(out.c_str(), 0755);
    if (auto r = demo.writeLane(0, out); !r) fail(r.error().message);
    if (auto r = demo.writeLane(1, out + "/mag_only"); !r) fail(r.error().message);
    if (vision)
      if (auto r = demo.logVision(out + "/vision.csv"); !r) fail(r.error().message);
  }
  const auto t0 = std::chrono::steady_clock::now();
  int last = -10;
  auto sum = sim::simulate(flown, *world, demo, [&](double f) {
    const int pct = static_cast<int>(f * 100.0);
    if (progress && pct >= last + 10) {
      std::fprintf(stderr, "magvis demo: %d %%\n", pct);
      last = pct - pct % 10;
    }
  });
  if (!sum) fail(sum.error().message);
  DemoRun r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!demo.lost()) fail("the flight ended before the calibration box was completed: no GNSS-denied part to evaluate");
  if (!demo.fitError().empty()) fail("Tolles-Lawson fit on the calibration box: " + demo.fitError());
  if (auto f = demo.finish(); !f) fail(f.error().message);
  r.seed = s.seed;
  r.duration_s = sum->duration_s;
  r.loss_s = demo.lossTime().seconds();
  r.fit = demo.fit();
  r.level_nT = demo.level();
  r.vision = demo.vision();
  r.vision_stats = demo.visionStats();
  r.landmark_tiles = demo.landmarkTiles();
  for (int k = 0; k < kLanes; ++k) {
    Lane& l = demo.lane(k);
    r.lanes[k].eval = l.eval;
    r.lanes[k].accounting = l.engine->accounting();
    r.lanes[k].nees = std::move(l.nees);
    r.lanes[k].crlb_drms = l.crlbDrms();
    r.lanes[k].water_epochs = l.water_epochs;
    if (l.water_epochs) r.lanes[k].water_max_err = l.water_max_err;
  }
  return r;
}

std::string laneJson(const LaneResult& l, const char* indent) {
  return evaluationJson(l.eval, l.accounting, indent) + ",\n" + indent + "\"crlb_drms_m\": " + num(l.crlb_drms) +
         ",\n" + indent + "\"over_water\": {\"epochs\": " + std::to_string(l.water_epochs) +
         ", \"max_err_m\": " + num(l.water_max_err) + "}";
}

void printRun(const DemoRun& r, const sim::Scenario& s, double imu_rate_Hz) {
  const mag::TlFit& fit = r.fit;
  std::printf("magvis demo: %s, seed %llu, %.0f s of flight (IMU %.0f Hz) in %.1f s of computing (%.0fx real time)\n",
              s.name.c_str(), static_cast<unsigned long long>(r.seed), r.duration_s, imu_rate_Hz, r.wall_s,
              r.duration_s / r.wall_s);
  std::printf("calibration box: %zu samples, improvement ratio %.1f (std %.2f -> %.3f nT), condition %.3g, level %.1f nT\n",
              fit.samples, fit.improvement_ratio, fit.std_before_nT, fit.std_after_nT, fit.condition_number_excited,
              r.level_nT);
  std::printf("GNSS lost at %.1f s; evaluated over the %.0f s after it at 1 Hz\n\n", r.loss_s, r.duration_s - r.loss_s);
  std::printf("%-12s %9s %9s %9s %9s %9s %9s %10s %9s\n", "aiding", "DRMS m", "CEP50 m", "CEP95 m", "max m", "final m",
              "CRLB m", "NEES(9)", "mag NIS");
  for (int k = 0; k < kLanes; ++k) {
    const LaneResult& l = r.lanes[k];
    std::printf("%-12s %9.1f %9.1f %9.1f %9.1f %9.1f %9s %10.2f %9s\n", laneName(k, r.vision), l.eval.errors.drms(),
                l.eval.errors.cep(50), l.eval.errors.cep(95), l.eval.errors.max(), l.eval.errors.final(),
                std::isfinite(l.crlb_drms) ? num(std::round(l.crlb_drms * 10.0) / 10.0).c_str() : "-",
                l.eval.nees.mean(), l.eval.nis.count() ? num(l.eval.nis.mean()).c_str() : "-");
  }
  const LaneResult& m = r.lanes[1];
  using engine::Outcome;
  using engine::Sensor;
  const engine::Accounting& acc = m.accounting;
  std::printf("\nmag only: %llu magnetometer samples fused, %llu gated, %llu off the map, %llu before calibration\n",
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kFused)),
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kGate)),
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kOffMap)),
              static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kDisabled)));
  std::printf("NEES(9) 95 %% interval for the mean of independent samples: %.2f .. %.2f\n",
              m.eval.nees.bounds95().first, m.eval.nees.bounds95().second);
  std::printf("mag only: filter DRMS / CRLB %.2f; free INS / filter %.1f\n", m.eval.errors.drms() / m.crlb_drms,
              r.lanes[2].eval.errors.drms() / m.eval.errors.drms());
  std::printf("over the lake (no position fixes): %zu s; %s max error there %.1f m\n", r.lanes[0].water_epochs,
              laneName(0, r.vision), r.lanes[0].water_max_err);
  if (r.vision) {
    std::printf("\n");
    r.vision_stats.print();
    std::printf("vision: %zu landmark tiles built from the reference imagery\n", r.landmark_tiles);
  }
}

void writeSummary(const std::string& path, const DemoRun& r, const sim::Scenario& s) {
  std::ofstream j(path);
  const LaneResult& top = r.lanes[0];
  j << "{\n  \"scenario\": \"" << s.name << "\",\n  \"seed\": " << r.seed << ",\n  \"aiding\": \""
    << laneName(0, r.vision) << "\",\n"
    << laneJson(top, "  ") << ",\n  \"ins_drms_m\": " << num(r.lanes[2].eval.errors.drms())
    << ",\n  \"duration_s\": " << num(r.duration_s) << ",\n  \"evaluated_from_s\": " << num(r.loss_s)
    << ",\n  \"wall_s\": " << num(r.wall_s) << ",\n  \"realtime_factor\": " << num(r.duration_s / r.wall_s)
    << ",\n  \"tolles_lawson\": {\"improvement_ratio\": " << num(r.fit.improvement_ratio)
    << ", \"std_after_nT\": " << num(r.fit.std_after_nT) << ", \"level_nT\": " << num(r.level_nT)
    << "},\n  \"mag_only\": {\n"
    << laneJson(r.lanes[1], "    ") << "\n  },\n  \"ins_only\": {\n"
    << laneJson(r.lanes[2], "    ") << "\n  }";
  if (r.vision)
    j << ",\n  \"vision\": {\n" << r.vision_stats.json("    ") << ",\n    \"landmark_tiles\": " << r.landmark_tiles
      << "\n  }";
  j << "\n}\n";
  if (!j) fail(path + ": write failed");
}

// Monte Carlo over seeds: per lane the mean DRMS and the average NEES over
// the runs at each epoch (ANEES), whose 95 % interval for M runs is
// [χ²(9M, 0.025), χ²(9M, 0.975)] / M (Bar-Shalom, Li & Kirubarajan 2001 §5.4.2).
void monteCarlo(const std::vector<DemoRun>& runs, const std::string& path) {
  const auto M = static_cast<double>(runs.size());
  const double lo = chiSquareQuantile(9.0 * M, 0.025) / M, hi = chiSquareQuantile(9.0 * M, 0.975) / M;
  std::ofstream j(path);
  j << "{\n  \"runs\": " << runs.size() << ",\n  \"seeds\": [";
  for (std::size_t i = 0; i < runs.size(); ++i) j << (i ? ", " : "") << runs[i].seed;
  j << "],\n  \"anees_bounds\": [" << num(lo) << ", " << num(hi) << "]";
  std::printf("\nMonte Carlo over %zu seeds (after the GNSS loss):\n", runs.size());
  std::printf("%-12s %10s %10s %11s %10s %16s\n", "aiding", "DRMS m", "CRLB m", "DRMS/CRLB", "ANEES", "epochs in 95 %");
  for (int k = 0; k < kLanes; ++k) {
    std::size_t n = runs.front().lanes[k].nees.size();
    double drms2 = 0.0, crlb2 = 0.0, water_max = 0.0;
    for (const DemoRun& r : runs) {
      if (r.lanes[k].water_epochs) water_max = std::max(water_max, r.lanes[k].water_max_err);
      n = std::min(n, r.lanes[k].nees.size());
      drms2 += r.lanes[k].eval.errors.drms() * r.lanes[k].eval.errors.drms();
      crlb2 += r.lanes[k].crlb_drms * r.lanes[k].crlb_drms;
    }
    const double drms = std::sqrt(drms2 / M), crlb = std::sqrt(crlb2 / M);
    double sum = 0.0;
    std::size_t inside = 0;
    for (std::size_t e = 0; e < n; ++e) {
      double a = 0.0;
      for (const DemoRun& r : runs) a += r.lanes[k].nees[e];
      a /= M;
      sum += a;
      if (a >= lo && a <= hi) ++inside;
    }
    const double anees = n ? sum / static_cast<double>(n) : std::nan("");
    const double frac = n ? static_cast<double>(inside) / static_cast<double>(n) : std::nan("");
    std::printf("%-12s %10.1f %10s %11s %10.2f %15.1f%%\n", laneName(k, runs.front().vision), drms,
                std::isfinite(crlb) ? num(crlb).c_str() : "-", std::isfinite(crlb) ? num(drms / crlb).c_str() : "-",
                anees, 100.0 * frac);
    j << ",\n  \"" << laneKey(k, runs.front().vision) << "\": {\"drms_m\": " << num(drms) << ", \"crlb_drms_m\": " << num(crlb)
      << ", \"anees_mean\": " << num(anees) << ", \"anees_fraction_inside\": " << num(frac) << ", \"epochs\": " << n
      << ", \"over_water_max_err_m\": " << num(water_max)
      << ", \"drms_per_seed_m\": [";
    for (std::size_t i = 0; i < runs.size(); ++i) j << (i ? ", " : "") << num(runs[i].lanes[k].eval.errors.drms());
    j << "]}";
  }
  std::printf("ANEES 95 %% interval for %zu runs: %.2f .. %.2f\n", runs.size(), lo, hi);
  j << "\n}\n";
  if (!j) fail(path + ": write failed");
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

  ::mkdir(a.out.c_str(), 0755);
  std::vector<DemoRun> runs;
  const std::uint64_t seed0 = s.seed;
  for (int i = 0; i < a.runs; ++i) {
    s.seed = seed0 + static_cast<std::uint64_t>(i);
    runs.push_back(runOnce(s, a, i == 0 ? a.out : std::string(), a.runs == 1));
    if (i == 0) {
      printRun(runs.back(), s, a.imu_rate_Hz);
      writeSummary(a.out + "/summary.json", runs.back(), s);
    } else {
      const DemoRun& r = runs.back();
      std::printf("seed %llu: DRMS %s %.1f m, mag only %.1f m (CRLB %.1f m), INS only %.1f m; NEES mag only %.2f\n",
                  static_cast<unsigned long long>(r.seed), laneName(0, r.vision), r.lanes[0].eval.errors.drms(), r.lanes[1].eval.errors.drms(),
                  r.lanes[1].crlb_drms, r.lanes[2].eval.errors.drms(), r.lanes[1].eval.nees.mean());
    }
    std::fflush(stdout);
  }
  if (a.runs > 1) monteCarlo(runs, a.out + "/montecarlo.json");
  if (!a.no_report) {
    for (const std::string& dir : {a.out, a.out + "/mag_only"}) {
      auto r = writeReport(dir);
      if (!r) {
        std::fprintf(stderr, "magvis demo: report not drawn: %s\n", r.error().message.c_str());
        break;
      }
      std::printf("plots in %s/: track.png, error_ne.png, innovations.png, track.kml\n", dir.c_str());
      for (const std::string& n : r->notes) std::printf("  note: %s\n", n.c_str());
    }
  }
  std::printf("wrote %s/summary.json%s; solutions, errors and innovations of the %s lane in %s/ and of\n"
              "the mag-only lane in %s/mag_only/\n",
              a.out.c_str(), a.runs > 1 ? (" and " + a.out + "/montecarlo.json").c_str() : "",
              laneName(0, runs.front().vision), a.out.c_str(), a.out.c_str());
}

}  // namespace

void addDemo(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "Simulate the embedded default scenario (an hour: climb, Tolles-Lawson calibration box at 3 km, then\n"
      "GNSS-denied survey lines at 300 m over fields, towns, forest and a lake) and navigate it three ways:\n"
      "magnetometer + vision (every 1 Hz camera frame rendered and run through the vision pipeline against\n"
      "landmarks of the reference imagery), magnetometer only, INS only, with the Cramer-Rao bound of each\n"
      "aiding beside the filter. Prints the accuracy table and the vision figures and writes OUT/summary.json\n"
      "(with a `vision` object: frames, fixes accepted and rejected by reason, fix errors, processing times),\n"
      "the mag + vision lane's solution (solution.h5/.csv at 10 Hz),\n"
      "errors against the truth with the filter's and the CRLB's 1-sigma (errors.csv), magnetometer innovations\n"
      "(innovations.csv), one row per camera frame (vision.csv), truth.csv and map.csv into OUT/, the same\n"
      "for the mag-only lane into OUT/mag_only/,\n"
      "and the plots of `magvis report` for both. --runs N repeats the flight over N seeds and adds the Monte\n"
      "Carlo figures (mean DRMS, average NEES over the runs against its chi-square bounds) in\n"
      "OUT/montecarlo.json.");
  cmd->add_option("-o,--output", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "Another scenario file instead of the embedded default");
  cmd->add_option("--seed", a->seed, "Override the scenario's seed")->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", a->duration_s, "Stop after this many seconds [s]")->check(CLI::NonNegativeNumber);
  cmd->add_option("--imu-rate", a->imu_rate_Hz, "IMU rate of the simulation [Hz] (a multiple of 10)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--runs", a->runs, "Monte Carlo: fly the scenario with N seeds (seed, seed+1, ...)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "Do not render the plots");
  cmd->add_option("--mag-noise", a->mag_noise_nT,
                  "Magnetometer measurement 1-sigma the filter (and the CRLB) assume, incl. map and linearization\n"
                  "error [nT] (default: the navigator's, 0.4 nT)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--fixes", a->fixes,
                  "Position fixes after the GNSS loss: vision (the camera frames through the vision pipeline),\n"
                  "stand-in (the simulator's fixes with their configured noise and outages; much faster), or auto\n"
                  "(vision when the scenario has a camera)")
      ->check(CLI::IsMember({"auto", "vision", "stand-in"}))
      ->capture_default_str();
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
