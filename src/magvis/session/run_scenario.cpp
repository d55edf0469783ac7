#include "magvis/session/run_scenario.hpp"

#include "magvis/sim/magnetic_world.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <cmath>
#include <random>

#include "magvis/io/flight_file.hpp"
#include "magvis/io/map_grid_csv.hpp"
#include "magvis/ins/nav_error.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/session/run_output.hpp"
#include "magvis/session/session.hpp"
#include "magvis/session/summary.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "magvis/sim/reference_imagery.hpp"

namespace magvis::session {

namespace {

// streamSeed() stream of the initial alignment error (the simulator's streams are 1..7).
constexpr std::uint64_t kStreamInitialError = 100;
constexpr std::size_t kNone = static_cast<std::size_t>(-1);

// The simulator's samples into the session, with the schedule of the flight
// plan: calibrating while the aircraft flies the calibration box, GNSS lost
// as it leaves it.
//
// With a base station the flight runs up to one base-station period behind:
// a magnetometer reading waits for the first base reading at or after its
// time, and every sample after it waits with it, so the session sees the
// streams in the simulator's order. The reading then loses the base station
// interpolated to its time, less the first reading (as `magvis run --diurnal
// base_station` does on a file, io::baseStationVariation). Holding the latest
// reading instead steps the correction at each new reading (the temporal
// variation of a second and the base noise, ~0.2 nT), and the χ² gate
// refused 3.6 % of the magnetometer updates on the default scenario
// (docs/mag.md). After the last reading the latest is held.
class ScenarioSink : public sim::SimulationSink {
 public:
  ScenarioSink(const sim::Scenario& s, const sim::SimulationWorld& w, Session& session)
      : w_(w), session_(session), lag_(s.base_station.enabled) {
    for (std::size_t i = 0; i < s.trajectory.items.size(); ++i)
      if (s.trajectory.items[i].type == sim::PlanItemType::kCalibrationBox) {
        box_item_ = i;
        break;
      }
  }
  void imu(const ImuSample& m) override {
    later([this, m] { keep(session_.imu(m)); });
  }
  void truth(const TruthSample& t, const Vec3&, const ins::NavState&, std::size_t leg) override {
    later([this, t, leg] {
      const std::size_t item = w_.route.legs[std::min(leg, w_.route.legs.size() - 1)].item;
      if (box_item_ != kNone) {
        keep(session_.setCalibrating(item == box_item_ && !session_.lost(), t.t));
        if (!session_.lost() && item > box_item_) session_.loseGnss(t.t);
      }
      session_.truth(t);
    });
  }
  void baro(const BaroSample& b, double, double) override {
    later([this, b] { session_.baro(b); });
  }
  void baseStation(const sim::BaseStationSample& b) override {
    if (base_.t_s.empty()) {
      base_.datum_nT = b.value_nT;  // the first reading
      base_.period_s = kInf;        // the ends held
    }
    base_.t_s.push_back(b.t.seconds());
    base_.value_nT.push_back(b.value_nT);
    drain();
  }
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms&) override {
    if (!lag_) return session_.scalarMag(s);
    pending_.push_back(Pending{{}, s});
    drain();
  }
  /// The samples still waiting at the end of the flight, the latest reading held.
  void flush() { drain(true); }
  std::uint64_t baseReadings() const { return base_.t_s.size(); }
  void vectorMag(const VectorMagSample& v, const Vec3&, const Vec3&) override {
    later([this, v] { keep(session_.vectorMag(v)); });
  }
  void fix(const PositionFix& f) override {
    later([this, f] { session_.fix(f); });
  }
  void cameraExposure(const CameraFrameInfo& f, const ins::NavState& truth) override {
    later([this, f, truth] { session_.camera(f, truth); });
  }
  const Result<void>& status() const { return status_; }

 private:
  struct Pending {
    std::function<void()> run;
    std::optional<ScalarMagSample> scalar;  // corrected when a reading at or after its time is known
  };
  // Now without a base station or when nothing waits; otherwise in its turn.
  template <class F>
  void later(F&& f) {
    if (!lag_ || pending_.empty()) return f();
    pending_.push_back(Pending{std::forward<F>(f), std::nullopt});
  }
  // The waiting samples in their order, up to the first magnetometer reading
  // no base reading at or after its time covers yet (all of them at the end).
  void drain(bool end = false) {
    while (!pending_.empty()) {
      Pending& e = pending_.front();
      if (e.scalar) {
        if (!end && (base_.t_s.empty() || base_.t_s.back() < e.scalar->t.seconds())) return;
        scalarNow(*e.scalar);
      } else {
        e.run();
      }
      pending_.pop_front();
    }
  }
  // The reading less the base station interpolated to its time, less the
  // first reading (held beyond the last reading; with one reading, 0).
  void scalarNow(const ScalarMagSample& s) {
    ScalarMagSample c = s;
    if (!base_.t_s.empty())
      c.value_nT -= io::baseStationVariation(base_, s.t.seconds(), kInf)
                        .value_or(base_.value_nT.back() - base_.datum_nT);
    session_.scalarMag(c);
  }
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  void keep(Result<void> r) {
    if (status_ && !r) status_ = std::move(r);
  }
  const sim::SimulationWorld& w_;
  Session& session_;
  const bool lag_;
  std::size_t box_item_ = kNone;
  Result<void> status_;
  std::deque<Pending> pending_;
  io::BaseStationRecord base_;  // the readings so far; datum the first, period ∞ (the ends held)
};

}  // namespace

Result<RunResult> runScenario(const sim::Scenario& s, const ScenarioRunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  auto mw = sim::buildMagneticWorld(s);
  if (!mw) return mw.error();
  std::string warning;
  auto field = mag::loadMainField(s.main_field, &warning);
  if (!field) return Error{"main_field: " + field.error().message};
  if (!warning.empty() && o.warning) o.warning(warning);
  const bool vision = o.fixes == Fixes::kVision || (o.fixes == Fixes::kAuto && s.camera.enabled);
  if (vision && !s.camera.enabled) return Error{"vision fixes: the scenario has no camera (camera.enabled is false)"};
  sim::Scenario flown = s;
  flown.camera.enabled = vision;  // no frames to render when the stand-in fixes are used
  auto world = sim::buildWorld(flown, mw->map, *field, mw->source, mw->truth);
  if (!world) return world.error();

  // The navigators start with an alignment error drawn from their own initial
  // covariance (its own seeded stream), as a real INS would: a filter started
  // at the exact truth looks conservative in the states the aiding barely
  // observes (heading) and its NEES says nothing.
  SessionOptions so;
  engine::EngineOptions& eo = so.engine;
  eo.navigator.imu = s.imu.errors;
  eo.navigator.year = s.year;
  eo.imu_period_s = 1.0 / s.trajectory.rate_Hz;
  if (o.mag_noise_nT > 0.0) eo.navigator.mag_noise_nT = o.mag_noise_nT;
  sim::FlightSynthesizer probe(world->route, s.trajectory);
  const engine::NavigatorOptions& no = eo.navigator;
  std::mt19937_64 rng(sim::streamSeed(s.seed, kStreamInitialError));
  std::normal_distribution<double> n01;
  const auto draw = [&](double sx, double sy, double sz) { return Vec3(sx * n01(rng), sy * n01(rng), sz * n01(rng)); };
  const Vec3 dp = draw(no.init_pos_sigma_m, no.init_pos_sigma_m, no.init_pos_sigma_m);
  const Vec3 dv = draw(no.init_vel_sigma_m_s, no.init_vel_sigma_m_s, no.init_vel_sigma_m_s);
  const Vec3 psi = draw(no.init_tilt_sigma_rad, no.init_tilt_sigma_rad, no.init_heading_sigma_rad);
  so.start = ins::perturb(probe.truth(), dp, dv, psi);
  so.maps = world->maps;
  so.field = std::make_shared<mag::MainField>(world->main_field);
  so.year = s.year;
  so.calibration_fit.band.fs_Hz = s.scalar_mag.rate_Hz;
  so.calibration_fit.model.derivative = mag::TlDerivative::kBackward;  // no latency in the streaming compensation
  so.schedule.mag_from_loss = true;
  if (world->terrain) {
    auto terrain = world->terrain;
    so.over_water = [terrain](const TruthSample& t) {
      return terrain->at(t.lat_rad, t.lon_rad) == sim::TerrainClass::kWater;
    };
  }
  const auto every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 * s.trajectory.rate_Hz)));
  LaneSpec top = LaneSpec::make(vision ? "mag + vision" : "mag + fixes", vision ? "mag_vision" : "mag_fixes", true,
                                true, vision, true);
  LaneSpec mag_only = LaneSpec::make("mag only", "mag_only", true, false, false, true);
  LaneSpec ins_only = LaneSpec::make("INS only", "ins_only", false, false, false, false, true);
  if (!o.out.empty()) {
    ::mkdir(o.out.c_str(), 0755);
    top.out_dir = o.out;
    mag_only.out_dir = o.out + "/mag_only";
    ::mkdir(mag_only.out_dir.c_str(), 0755);
    for (const std::string& dir : {top.out_dir, mag_only.out_dir})
      if (auto r = clearRunOutputs(dir); !r) return r.error();
    for (LaneSpec* l : {&top, &mag_only}) {  // 10 Hz in both files
      l->h5_every = every;
      l->csv_every = 1;
      if (auto r = io::writeMapGridCsv(l->out_dir + "/map.csv", world->maps->levels().front()); !r) return r.error();
    }
  }
  so.lanes = {top, mag_only, ins_only};

  std::unique_ptr<VisionAid> aid;
  if (vision) {
    if (!world->camera) return Error{"the scenario's camera was not built (camera.enabled is false)"};
    VisionAidOptions vo;
    vo.fix = o.vision;
    vo.latency_s = o.vision_latency_s >= 0.0 ? o.vision_latency_s : s.camera.latency_s;
    if (!o.out.empty()) vo.log_path = o.out + "/vision.csv";
    auto landmarks = std::make_shared<const vision::LandmarkStore>(world->reference, vo.fix.detector);
    auto a = VisionAid::create(std::make_shared<RenderedFrames>(world->camera), world->camera->camera(), landmarks, vo);
    if (!a) return a.error();
    aid = std::move(*a);
  }
  auto session = Session::create(std::move(so), std::move(aid));
  if (!session) return session.error();
  ScenarioSink sink(flown, *world, **session);
  auto sum = sim::simulate(flown, *world, sink, o.progress, o.stop);
  if (!sum) return sum.error();
  sink.flush();
  if (!sink.status()) return sink.status().error();
  if (!sum->stopped && !(*session)->lost())
    return Error{"the flight ended before the calibration box was completed: no GNSS-denied part to evaluate"};
  auto r = (*session)->finish();
  if (!r) return r.error();
  r->complete = !sum->stopped;
  r->source = s.name;
  r->seed = s.seed;
  r->duration_s = sum->duration_s;
  r->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r->map_source = mw->source;
  r->main_field = world->main_field.description();
  r->compensation = "fitted in flight on the calibration box";
  if (sink.baseReadings() > 0)
    r->labels.emplace_back("diurnal", "base station: " + std::to_string(sink.baseReadings()) +
                                          " readings, interpolated to each magnetometer reading (less the first; "
                                          "the flight one reading behind)");
  return r;
}

Result<MonteCarloResult> monteCarlo(const sim::Scenario& s, const ScenarioRunOptions& o, int runs,
                                    const std::function<void(const RunResult&)>& each) {
  if (runs < 1) return Error{"Monte Carlo: " + std::to_string(runs) + " runs: expected at least 1"};
  std::vector<RunResult> results;
  sim::Scenario si = s;
  bool complete = true;
  for (int i = 0; i < runs && complete; ++i) {
    si.seed = s.seed + static_cast<std::uint64_t>(i);
    ScenarioRunOptions oi = o;
    if (i > 0) oi.out.clear();
    auto r = runScenario(si, oi);
    if (!r) return Error{"seed " + std::to_string(si.seed) + ": " + r.error().message};
    if (each) each(*r);
    complete = r->complete;
    // A run stopped part way covers another flight than the others.
    if (complete || i == 0) results.push_back(std::move(*r));
  }
  MonteCarloResult m = monteCarloStatistics(std::move(results));
  m.runs_asked = runs;
  m.complete = complete;
  return m;
}

std::string scenarioText(const RunResult& r) {
  std::string out = format(
      "magvis demo: %s, seed %llu, %.0f s of flight (IMU %.0f Hz) in %.1f s of computing (%.0fx real time)\n",
      r.source.c_str(), static_cast<unsigned long long>(r.seed), r.duration_s, r.imu_rate_Hz, r.wall_s,
      r.duration_s / r.wall_s);
  for (const auto& [k, v] : r.labels)
    if (k == "diurnal") out += "diurnal: " + v + "\n";
  if (r.tolles_lawson) {
    const mag::TlFit& fit = r.tolles_lawson->fit;
    out += format(
        "calibration box: %zu samples, improvement ratio %.1f (std %.2f -> %.3f nT), condition %.3g, level %.1f nT\n",
        fit.samples, fit.improvement_ratio, fit.std_before_nT, fit.std_after_nT, fit.condition_number_excited,
        r.tolles_lawson->level_nT);
  }
  out += format("main field: %s\n", r.main_field.c_str());
  out += format("GNSS lost at %.1f s; evaluated over the %.0f s after it at 1 Hz\n\n", r.loss_s,
                r.duration_s - r.loss_s);
  out += summaryText(r);
  using engine::Outcome;
  using engine::Sensor;
  if (const LaneResult* m = r.lane("mag_only")) {
    const engine::Accounting& acc = m->accounting;
    out += format(
        "\nmag only: %llu magnetometer samples fused, %llu gated, %llu off the map, %llu before calibration\n",
        static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kFused)),
        static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kGate)),
        static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kOffMap)),
        static_cast<unsigned long long>(acc.count(Sensor::kScalarMag, Outcome::kDisabled)));
    out += format("NEES(9) 95 %% interval for the mean of independent samples: %.2f .. %.2f\n",
                  m->eval.nees.bounds95().first, m->eval.nees.bounds95().second);
    if (const LaneResult* ins = r.lane("ins_only"))
      out += format("mag only: filter DRMS / CRLB %.2f; free INS / filter %.1f\n",
                    m->eval.errors.drms() / m->crlb_drms_m, ins->eval.errors.drms() / m->eval.errors.drms());
  }
  const LaneResult& top = r.lanes.front();
  out += format("over the lake (no position fixes): %zu s; %s max error there %.1f m\n", top.water_epochs,
                top.name.c_str(), top.water_max_err_m);
  out += format("%s: %llu position fixes fused through the delayed-measurement path (%llu replays)\n", top.name.c_str(),
                static_cast<unsigned long long>(top.accounting.count(Sensor::kPositionFix, Outcome::kFused)),
                static_cast<unsigned long long>(top.accounting.replays));
  if (r.vision) {
    out += "\n" + r.vision->text();
    out += format("vision: %zu landmark tiles built from the reference imagery\n", r.landmark_tiles);
  }
  return out;
}

}  // namespace magvis::session
