#include "magvis/session/run_flight.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "magvis/io/flat_ins.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/io/map_grid_csv.hpp"
#include "magvis/session/flight_setup.hpp"
#include "magvis/session/run_output.hpp"
#include "magvis/session/session.hpp"
#include "magvis/session/summary.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/flight_simulator.hpp"

namespace magvis::session {

namespace {

std::string seconds(double s) {
  std::ostringstream o;
  o << s;
  return o.str();
}

// The camera of a recorded flight (--vision): its scenario's renderer over
// its scenario's imagery.
Result<std::unique_ptr<VisionAid>> flightCamera(const FlightSetup& setup, const FlightRunOptions& o,
                                                std::int64_t& period_ns, int& width, int& height) {
  if (o.no_fixes) return Error{"--vision and --no-fixes: the vision fixes are position fixes"};
  sim::Scenario sc = setup.scenario;
  sc.camera.enabled = true;
  if (!(sc.camera.rate_Hz > 0.0))
    return Error{o.flight + ": the scenario's camera.rate_Hz is " + std::to_string(sc.camera.rate_Hz)};
  auto w = sim::buildWorld(sc, *setup.map, *setup.field, setup.map_source);
  if (!w) return Error{o.flight + ": the flight's camera cannot be rebuilt: " + w.error().message};
  VisionAidOptions vo;
  vo.fix = o.vision_options;
  vo.latency_s = o.vision_latency_s >= 0.0 ? o.vision_latency_s : sc.camera.latency_s;
  if (!o.out.empty()) vo.log_path = o.out + "/vision.csv";
  auto landmarks = std::make_shared<const vision::LandmarkStore>(w->reference, vo.fix.detector);
  period_ns = Time::fromSeconds(1.0 / sc.camera.rate_Hz).nanoseconds();
  width = w->camera->camera().intrinsics().width;
  height = w->camera->camera().intrinsics().height;
  return VisionAid::create(std::make_shared<RenderedFrames>(w->camera), w->camera->camera(), landmarks, vo);
}

}  // namespace

Result<FlightFileKind> flightFileKind(const std::string& path) {
  const std::string flat = io::whyNotAFlatInsFlight(path);
  if (flat.empty()) return FlightFileKind::kFlatIns;
  std::string magvis;
  if (auto f = io::H5File::open(path)) {
    auto fmt = f->readStringAttribute("/", "format");
    if (fmt && *fmt == io::kFlightFormat) return FlightFileKind::kMagvisFlight;
    magvis = fmt ? "its root attribute 'format' is '" + *fmt + "'" : "no root attribute 'format'";
  } else {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path + ": cannot be opened (" + std::strerror(errno) + ")"};
    char head[8] = {};
    in.read(head, sizeof head);
    magvis = std::string(head, sizeof head) == std::string("\x89HDF\r\n\x1a\n", 8) ? f.error().message : "not HDF5";
  }
  return Error{path + ": not a flight `magvis run` reads: not a magvis-flight file (" + magvis +
               "), and not a MagNav.jl/SGL flat flight: " + flat};
}

Result<RunResult> runFlight(const FlightRunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  // The options that become times must be times (1e30 s is not one).
  const auto notATime = [](const char* option, double s) {
    return Error{std::string(option) + " " + seconds(s) + ": expected a time in seconds within ±1e9 s"};
  };
  if (!(std::abs(o.fixes_until_s) <= 1e9)) return notATime("--fixes-until", o.fixes_until_s);
  if (!(std::abs(o.mag_from_s) <= 1e9)) return notATime("--mag-from", o.mag_from_s);
  if (o.calibrate_s && !(std::abs(o.calibrate_s->first) <= 1e9 && std::abs(o.calibrate_s->second) <= 1e9))
    return Error{"--calibrate " + seconds(o.calibrate_s->first) + ":" + seconds(o.calibrate_s->second) +
                 ": expected times in seconds within ±1e9 s"};
  auto setup = setUpFlight({o.flight, o.map, o.config, o.tl});
  if (!setup) return setup.error();
  if (!setup->field_warning.empty() && o.warning) o.warning(setup->field_warning);
  const io::FlightHeader& f = setup->flight;
  const sim::Scenario& scenario = setup->scenario;

  SessionOptions so;
  so.start = setup->start;
  so.engine = setup->options;
  so.maps = setup->maps;
  so.field = setup->field;
  so.year = scenario.year;
  if (setup->tl)
    so.compensation = SessionOptions::Compensation{setup->tl->model, setup->tl->fit.coef, setup->mag_period,
                                                   setup->tl->use_scalar_as_bt,
                                                   setup->tl->level ? setup->tl->level->offset_nT : 0.0};
  AidSchedule& a = so.schedule;
  a.use_mag = !o.no_mag;
  a.use_fixes = !o.no_fixes;
  a.use_baro = !o.no_baro;
  if (o.fixes_until_s >= 0.0) a.gnss_until = Time::fromSeconds(o.fixes_until_s);
  a.mag_from = Time::fromSeconds(o.mag_from_s);
  a.evaluate_from = f.first_truth->t;
  std::string compensation = setup->tl_source;
  if (o.calibrate_s) {
    const auto [t0, t1] = *o.calibrate_s;
    if (!(t1 > t0)) return Error{"--calibrate " + seconds(t0) + ":" + seconds(t1) + ": expected t0 < t1 [s]"};
    if (o.no_mag || o.mag_from_s < t1)
      return Error{"--calibrate " + seconds(t0) + ":" + seconds(t1) +
                   " needs the magnetometer to start after the segment: --mag-from " + seconds(t1) + " or later"};
    a.calibration = std::make_pair(Time::fromSeconds(t0), Time::fromSeconds(t1));
    so.calibration_fit.band.fs_Hz = scenario.scalar_mag.rate_Hz;
    so.calibration_fit.model.derivative = mag::TlDerivative::kBackward;  // no latency in the real-time path
    compensation = "fitted in flight on " + seconds(t0) + ":" + seconds(t1) + " s";
  }
  const bool truth_has_force = f.last_truth->f_ib_b.squaredNorm() > 0.0;
  LaneSpec main = LaneSpec::make("navigator", "navigator", true, o.vision, o.vision, truth_has_force);
  main.out_dir = o.out;
  main.h5_every = 1;  // every solution into HDF5, the CSV at 10 Hz
  main.csv_every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / so.engine.imu_period_s)));
  LaneSpec ins_only = LaneSpec::make("INS alone", "ins_only", false, false, false, false, true);
  so.lanes = {main, ins_only};
  if (!o.out.empty()) {
    ::mkdir(o.out.c_str(), 0755);
    if (auto r = clearRunOutputs(o.out); !r) return r.error();
    if (auto r = io::writeMapGridCsv(o.out + "/map.csv", *setup->map); !r) return r.error();
  }

  std::unique_ptr<VisionAid> aid;
  std::int64_t cam_period_ns = 0;
  int cam_w = 0, cam_h = 0;
  if (o.vision) {
    auto v = flightCamera(*setup, o, cam_period_ns, cam_w, cam_h);
    if (!v) return v.error();
    aid = std::move(*v);
  }
  auto session_or = Session::create(std::move(so), std::move(aid));
  if (!session_or) return session_or.error();
  Session& session = **session_or;

  std::optional<io::BaseStationRecord> base;
  if (!o.diurnal.empty()) {
    if (o.diurnal != "base_station")
      return Error{o.flight + ": --diurnal '" + o.diurnal +
                   "': on a magvis-flight file it takes base_station (the file's /base_station record)"};
    auto b = io::readBaseStation(o.flight);
    if (!b) return b.error();
    if (!*b)
      return Error{o.flight + ": --diurnal base_station: the file has no /base_station record (simulate it with the "
                              "scenario's base_station.enabled)"};
    base = std::move(**b);
  }
  constexpr double kBaseMaxGap_s = 10.0;
  auto reader = io::FlightReader::open(o.flight);
  if (!reader) return reader.error();
  const std::size_t total = f.imu_rows + f.truth_rows + f.baro_rows + f.scalar_rows + f.vector_rows + f.fix_rows;
  std::optional<TruthSample> last_truth;
  std::uint64_t frame = 0;
  std::optional<Time> camera_at;  // a camera tick whose frame follows the samples of its time
  const auto exposeCamera = [&]() -> Result<void> {
    const Time t = *camera_at;
    camera_at.reset();
    if (!last_truth || last_truth->t != t)
      return Error{o.flight + ": no truth at the camera exposure t = " + t.toString() +
                   ": --vision needs the truth at the camera's times (truth_rate_Hz a multiple of camera.rate_Hz)"};
    session.camera(CameraFrameInfo{t, frame++, 1, cam_w, cam_h, 0.002}, eval::truthState(*last_truth));
    return {};
  };
  bool stopped = false;
  std::optional<Time> last_imu;
  for (std::size_t k = 0;; ++k) {
    if (o.stop && k % 1024 == 0 && o.stop()) {
      stopped = true;
      break;
    }
    auto item = (*reader)->next();
    if (!item) return item.error();
    if (!*item) break;
    if (o.progress && k % 4096 == 0) o.progress(static_cast<double>(k + 1) / static_cast<double>(total));
    const SampleKey key = keyOf(**item);
    if (camera_at && *camera_at < key.t)
      if (auto c = exposeCamera(); !c) return c.error();
    if (const auto* t = std::get_if<TruthSample>(&**item)) {
      session.truth(*t);
      last_truth = *t;
      continue;
    }
    const auto* sample = std::get_if<Sample>(&**item);
    if (!sample) continue;
    if (const auto* m = std::get_if<ImuSample>(sample)) {
      if (auto s = session.imu(*m); !s) return s.error();
      last_imu = m->t;
      if (cam_period_ns > 0 && m->t.nanoseconds() % cam_period_ns == 0) camera_at = m->t;
    } else if (const auto* b = std::get_if<BaroSample>(sample)) {
      session.baro(*b);
    } else if (const auto* sm = std::get_if<ScalarMagSample>(sample)) {
      if (base) {
        const auto v = io::baseStationVariation(*base, sm->t.seconds(), kBaseMaxGap_s);
        if (!v)
          return Error{o.flight + ": --diurnal base_station: the record (" + format("%.3f", base->t_s.front()) +
                       " to " + format("%.3f", base->t_s.back()) +
                       " s) does not cover the magnetometer reading at t = " + sm->t.toString() +
                       " (or has a gap of more than 10 s there)"};
        ScalarMagSample corrected = *sm;
        corrected.value_nT -= *v;
        session.scalarMag(corrected);
      } else {
        session.scalarMag(*sm);
      }
    } else if (const auto* v = std::get_if<VectorMagSample>(sample)) {
      if (auto s = session.vectorMag(*v); !s) return Error{o.flight + ": " + s.error().message};
    } else if (const auto* x = std::get_if<PositionFix>(sample)) {
      session.fix(*x);
    }
  }
  if (o.progress && !stopped) o.progress(1.0);
  if (camera_at && !stopped)
    if (auto c = exposeCamera(); !c) return c.error();
  auto res = session.finish();
  if (!res) return res.error();
  // A run that fused no IMU sample navigated nothing: its figures are the
  // initial state's, not a result.
  const engine::Accounting& acc = res->lanes.front().accounting;
  if (!stopped && acc.count(engine::Sensor::kImu, engine::Outcome::kFused) == 0)
    return Error{o.flight + ": no IMU sample was fused (" + rejectedText(acc, engine::Sensor::kImu) +
                 "): a run that fused none is not a result"};
  res->source = o.flight;
  res->from_file = true;
  res->complete = !stopped;
  const Time last = stopped ? last_imu.value_or(f.first_imu->t) : f.last_imu->t;
  res->duration_s = last.seconds() - f.first_imu->t.seconds() + (last_imu ? setup->options.imu_period_s : 0.0);
  res->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res->map_source = setup->map_source;
  res->main_field = setup->field->description();
  res->compensation = compensation;
  if (base)
    res->labels.emplace_back("diurnal", "base station (" + o.flight +
                                            " /base_station): " + std::to_string(base->t_s.size()) +
                                            " readings subtracted, datum " + format("%.2f", base->datum_nT) + " nT");
  if (res->tolles_lawson) {
    std::ostringstream d;
    d << compensation << ": improvement ratio " << res->tolles_lawson->fit.improvement_ratio << ", level "
      << res->tolles_lawson->level_nT << " nT";
    res->compensation = d.str();
  }
  return res;
}

std::string flightText(const RunResult& r) {
  const LaneResult& m = r.lanes.front();
  std::string out = format("flight        %s: %.1f s, IMU %.4g Hz (closed loop on the raw IMU)\n", r.source.c_str(),
                           r.duration_s, r.imu_rate_Hz);
  out += format("map           %s\n", r.map_source.c_str());
  out += format("main field    %s\n", r.main_field.c_str());
  out += format("compensation  %s\n", r.compensation.c_str());
  for (const auto& [k, v] : r.labels)
    if (k == "diurnal") out += format("diurnal       %s\n", v.c_str());
  out += format("processed in  %.2f s (%.0fx real time; %.2f s in the navigator's engine, %.0fx real time)\n", r.wall_s,
                r.duration_s / r.wall_s, m.engine_s, r.duration_s / m.engine_s);
  out += accountingText(m.accounting);
  if (r.vision) {
    out += r.vision->text();
    out += format("vision: %llu recorded position fixes after --fixes-until not used (the camera's fixes instead)\n",
                  static_cast<unsigned long long>(r.recorded_fixes_not_used));
  }
  const LaneResult* ins = r.lane("ins_only");
  out += format("accuracy      DRMS %.2f m, CEP50 %.2f m, CEP95 %.2f m, max %.2f m, final %.2f m, NEES(9) %.2f\n"
                "              INS alone DRMS %.2f m; CRLB DRMS %s m\n",
                m.eval.errors.drms(), m.eval.errors.cep(50), m.eval.errors.cep(95), m.eval.errors.max(),
                m.eval.errors.final(), m.eval.nees.mean(), ins ? ins->eval.errors.drms() : std::nan(""),
                csvNumber(m.crlb_drms_m).c_str());
  return out;
}

}  // namespace magvis::session
