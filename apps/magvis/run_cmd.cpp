// `magvis run FLIGHT.h5 -o OUT/`: replays a recorded flight through the
// engine in time order (closed loop on the raw IMU) and, when the file has the
// truth, evaluates the solution against it.
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli_util.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/engine/calibration.hpp"
#include "magvis/engine/crlb.hpp"
#include "magvis/ins/nav_error.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/io/filter_config.hpp"
#include "magvis/io/flat_ins.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/io/solution_writer.hpp"
#include "magvis/io/tl_coefficients.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "magvis/vision/fix_worker.hpp"
#include "flight_setup.hpp"
#include "run_eval.hpp"
#include "run_flat.hpp"
#include "subcommands.hpp"
#include "vision_eval.hpp"

namespace magvis::app {

namespace {

namespace c = magvis::constants;

[[noreturn]] void fail(const std::string& msg) { app::fail("run", msg); }

struct RunArgs {
  std::string flight, out = "magvis-run", map, tl, calibrate;
  double fixes_until_s = -1.0;  // < 0: fixes throughout
  double mag_from_s = 0.0;
  bool no_fixes = false, no_mag = false, no_baro = false, vision = false;
  std::string mode = "auto";
  FlatRunOptions flat;  // the options only flat files use
};

std::pair<double, double> parseSpan(const std::string& s) {
  const auto colon = s.find(':');
  if (colon == std::string::npos) fail("--calibrate '" + s + "': expected t0:t1 [s]");
  try {
    return {std::stod(s.substr(0, colon)), std::stod(s.substr(colon + 1))};
  } catch (const std::exception&) {
    fail("--calibrate '" + s + "': expected t0:t1 [s]");
  }
}

void run(const RunArgs& a) {
  if (a.mode != "auto" && a.mode != "closed" && a.mode != "open" && a.mode != "magnav")
    fail("--mode " + a.mode + ": expected auto, closed, open or magnav");
  if (io::isFlatInsFlight(a.flight)) {
    if (a.mode == "closed") fail(a.flight + ": a flat flight has only an INS solution, no raw IMU: --mode open or magnav");
    if (a.vision) fail(a.flight + ": --vision needs a magvis-flight file (its scenario and truth render the frames)");
    if (!a.tl.empty() || !a.calibrate.empty() || a.fixes_until_s >= 0.0 || a.mag_from_s > 0.0)
      fail(a.flight + ": --tl, --calibrate, --fixes-until and --mag-from apply to magvis-flight files; give a compensated "
                      "scalar with --mag");
    FlatRunOptions o = a.flat;
    o.flight = a.flight;
    o.out = a.out;
    o.map = a.map;
    o.mode = a.mode == "auto" ? "open" : a.mode;
    o.no_mag = a.no_mag;
    o.no_baro = a.no_baro;
    runFlat(o);
    return;
  }
  if (a.mode == "open" || a.mode == "magnav")
    fail(a.flight + ": --mode " + a.mode + " runs on flat files with an INS solution (ins_lat, …); this file is not one");
  auto setup = setUpFlight({a.flight, a.map, a.flat.config, a.tl});
  if (!setup)
    fail(setup.error().message +
         "\n(`magvis run` reads magvis-flight files and MagNav.jl/SGL flat files with ins_* datasets)");
  const io::RecordedFlight& f = setup->flight;
  const mag::Map& map = *setup->map;
  const std::string& map_source = setup->map_source;
  const auto& maps = setup->maps;
  const mag::MainField* field = setup->field.get();
  if (!setup->field_warning.empty()) std::fprintf(stderr, "magvis run: warning: %s\n", setup->field_warning.c_str());
  const engine::EngineOptions& o = setup->options;
  const ins::NavState& start = setup->start;
  auto engine = setup->makeEngine();
  if (!engine) fail(engine.error().message);
  engine::Engine& e = **engine;
  const Time mag_period = setup->mag_period;
  std::string tl_source = setup->tl_source;
  // In flight: fitted when the segment ends, with the level fixed against the map.
  std::optional<engine::InFlightCalibration> calibration;
  if (!a.calibrate.empty()) {
    const auto [t0, t1] = parseSpan(a.calibrate);
    if (a.no_mag || a.mag_from_s < t1)
      fail("--calibrate " + a.calibrate + " needs the magnetometer to start after the segment: --mag-from " +
           std::to_string(t1) + " or later");
    mag::TlFitOptions fo;
    fo.band.fs_Hz = f.scenario.scalar_mag.rate_Hz;
    fo.model.derivative = mag::TlDerivative::kBackward;  // no latency in the real-time path
    calibration.emplace(Time::fromSeconds(t0), Time::fromSeconds(t1), fo);
    tl_source = "fitted in flight on " + a.calibrate + " s";
  }
  const mag::MapStack& maps_ref = *maps;

  ::mkdir(a.out.c_str(), 0755);
  // Every solution into HDF5; the CSV at 10 Hz.
  const auto every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / o.imu_period_s)));
  auto output = RunOutput::create(a.out, 1, every);
  if (!output) fail(output.error().message);
  RunEvaluation ev;
  (*output)->attach(e, &ev.nis);
  if (auto r = writeMapCsv(a.out + "/map.csv", map); !r) fail(r.error().message);

  // References beside the filter: the INS alone (the same fixes while they
  // last, the barometer, no magnetometer) and the CRLB at the truth with the
  // measurements the filter is offered (needs the truth's specific force).
  engine::Engine ins_only(start, o, maps, setup->field);
  const bool truth_has_force = !f.truth.empty() && f.truth.back().f_ib_b.squaredNorm() > 0.0;
  std::optional<engine::Crlb> crlb;
  if (truth_has_force) crlb.emplace(o.navigator, maps);
  eval::HorizontalErrors ins_errors;
  double crlb_sum2 = 0.0;
  std::size_t crlb_n = 0, crlb_truth = 0;

  // Vision (--vision): the flight's own camera re-renders each frame from the
  // recorded truth at its exposure time (the simulator's renderer and seed, so
  // the frames are those of the simulation), and the frame goes through the
  // vision pipeline with the filter's prior at that time. Position fixes
  // recorded in the file stand for GNSS until --fixes-until; after it the
  // camera's fixes take their place.
  std::unique_ptr<sim::SimulationWorld> vworld;
  std::shared_ptr<const vision::LandmarkStore> vlandmarks;
  std::unique_ptr<vision::FixWorker> vworker;
  VisionStats vstats;
  VisionLog vlog;
  std::int64_t cam_period_ns = 0;
  std::size_t vtruth = 0;
  std::uint64_t frame_index = 0, recorded_fixes_dropped = 0;
  if (a.vision) {
    if (a.no_fixes) fail("--vision and --no-fixes: the vision fixes are position fixes");
    sim::Scenario sc = f.scenario;
    sc.camera.enabled = true;
    if (!(sc.camera.rate_Hz > 0.0)) fail(a.flight + ": the scenario's camera.rate_Hz is " + std::to_string(sc.camera.rate_Hz));
    auto w = sim::buildWorld(sc, map, *field, map_source);
    if (!w) fail(a.flight + ": the flight's camera cannot be rebuilt: " + w.error().message);
    vworld = std::make_unique<sim::SimulationWorld>(std::move(*w));
    const vision::FixOptions fo;
    vlandmarks = std::make_shared<const vision::LandmarkStore>(vworld->camera->reference(), fo.detector);
    vworker = std::make_unique<vision::FixWorker>(vision::FixEstimator(vworld->camera->camera(), vlandmarks, fo));
    cam_period_ns = Time::fromSeconds(1.0 / sc.camera.rate_Hz).nanoseconds();
    if (auto r = vlog.open(a.out + "/vision.csv"); !r) fail(r.error().message);
  }

  std::size_t next_truth = 0;
  double engine_s = 0.0;  // time spent in the filter's engine alone
  const auto order = io::mergeInTimeOrder(f);
  bool fixes_on = !a.no_fixes, mag_on = !a.no_mag && a.mag_from_s <= 0.0;
  double last_scalar = 0.0;
  e.setAids(mag_on, fixes_on, !a.no_baro);
  ins_only.setAids(false, fixes_on, !a.no_baro);
  std::fflush(stdout);
  Progress progress("run", order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const io::RecordedSample& r = order[k];
    progress.at(k + 1);
    const double t = r.t.seconds();
    if (fixes_on && a.fixes_until_s >= 0.0 && t > a.fixes_until_s) {
      fixes_on = false;
      e.setAids(mag_on, a.vision, !a.no_baro);  // with --vision the engine keeps taking (the camera's) fixes
      ins_only.setAids(false, false, !a.no_baro);
    }
    if (!mag_on && !a.no_mag && t >= a.mag_from_s) {
      mag_on = true;
      e.setAids(true, fixes_on || a.vision, !a.no_baro);
    }
    using K = io::RecordedSample::Kind;
    const auto mag_reached = [&] {
      const engine::Accounting c = e.accounting();
      return c.count(engine::Sensor::kScalarMag, engine::Outcome::kFused) +
             c.count(engine::Sensor::kScalarMag, engine::Outcome::kGate);
    };
    const std::uint64_t mag_before = mag_reached();
    const auto t0 = std::chrono::steady_clock::now();
    switch (r.kind) {
      case K::kImu: e.push(f.imu[r.index]); break;
      case K::kBaro: e.push(f.baro[r.index]); break;
      case K::kScalarMag:
        last_scalar = f.scalar_mag[r.index].value_nT;
        e.push(f.scalar_mag[r.index]);
        break;
      default: break;
    }
    engine_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    switch (r.kind) {
      case K::kImu:
        ins_only.push(f.imu[r.index]);
        if (crlb)
          for (; crlb_truth < f.truth.size() && f.truth[crlb_truth].t <= r.t; ++crlb_truth)
            if (crlb_truth > 0) crlb->truth(f.truth[crlb_truth], (f.truth[crlb_truth].t - f.truth[crlb_truth - 1].t).seconds());
        break;
      case K::kBaro:
        ins_only.push(f.baro[r.index]);
        if (crlb && !a.no_baro) crlb->baro();
        break;
      case K::kScalarMag:
        break;
      case K::kVectorMag:
        if (calibration) {
          if (calibration->due(r.t)) {
            auto cal = calibration->finish(*field, f.scenario.year, maps_ref);
            if (!cal) fail(a.flight + " (--calibrate " + a.calibrate + "): " + cal.error().message);
            if (auto ok = e.setCompensation(calibration->options().model, cal->fit.coef, mag_period, false); !ok)
              fail(ok.error().message);
            e.setMagBias(cal->level_offset_nT);
            std::ostringstream d;
            d << "fitted in flight on " << a.calibrate << " s: improvement ratio " << cal->fit.improvement_ratio
              << ", level " << cal->level_offset_nT << " nT";
            tl_source = d.str();
          } else {
            calibration->add(r.t, f.vector_mag[r.index].B_b_nT, last_scalar, e.navigator().state().lla);
          }
        }
        {
          const auto tv = std::chrono::steady_clock::now();
          e.push(f.vector_mag[r.index]);
          engine_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - tv).count();
        }
        break;
      case K::kFix: {
        if (a.vision && !fixes_on) {  // GNSS lost: the camera's fixes instead
          ++recorded_fixes_dropped;
          ins_only.push(f.fixes[r.index]);
          break;
        }
        const auto tf = std::chrono::steady_clock::now();
        e.push(f.fixes[r.index]);
        engine_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();
        ins_only.push(f.fixes[r.index]);
        if (crlb && fixes_on) crlb->positionFix(f.fixes[r.index].cov_ned_m2);
        break;
      }
    }
    if (crlb && mag_reached() > mag_before) crlb->magnetometer();
    if (r.kind == K::kImu) {
      // Truth at 1 Hz, at the navigator's current time.
      while (next_truth < f.truth.size() && f.truth[next_truth].t < r.t) ++next_truth;
      if (next_truth < f.truth.size() && f.truth[next_truth].t == r.t && r.t.nanoseconds() % 1000000000 == 0) {
        const TruthSample& tr = f.truth[next_truth];
        ev.add(tr, e.navigator());
        const ins::NavError ie = ins::navError(truthState(tr), ins_only.navigator().state());
        ins_errors.add(ie.dp_n.x(), ie.dp_n.y());
        const Mat2 cr = crlb ? Mat2(crlb->P().topLeftCorner<2, 2>()) : Mat2::Zero();
        if (crlb) {
          crlb_sum2 += cr.trace();
          ++crlb_n;
        }
        (*output)->truth(tr, e.navigator().state(), e.navigator().P().topLeftCorner<2, 2>(), crlb ? &cr : nullptr,
                         ie.horizontal());
      }
    }
    if (vworker && r.kind == K::kImu && r.t.nanoseconds() % cam_period_ns == 0) {
      while (vtruth < f.truth.size() && f.truth[vtruth].t < r.t) ++vtruth;
      if (vtruth >= f.truth.size() || f.truth[vtruth].t != r.t)
        fail(a.flight + ": no truth at the camera exposure t = " + r.t.toString() +
             ": --vision needs the truth at the camera's times (truth_rate_Hz a multiple of camera.rate_Hz)");
      const ins::NavState truth = truthState(f.truth[vtruth]);
      const vision::PosePrior prior = priorOf(e.navigator());
      const vision::FixResult res =
          locateRendered(*vworker, *vworld->camera, truth, frame_index++, r.t, prior, vstats, vlog);
      const auto tf = std::chrono::steady_clock::now();
      const bool fused = offerFix(e, res, !fixes_on, vstats);  // while the recorded fixes (GNSS) last: scored only
      engine_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();
      if (fused && crlb) crlb->positionFix(res.fix.cov_ned_m2);
    }
  }
  const double wall = engine_s;
  const double crlb_drms = crlb_n ? std::sqrt(crlb_sum2 / static_cast<double>(crlb_n)) : std::nan("");
  e.flush();  // the last solutions, before the files close
  if (auto r = (*output)->finish(); !r) fail(r.error().message);
  const double duration = f.imu.back().t.seconds() - f.imu.front().t.seconds() + o.imu_period_s;
  const engine::Accounting acc = e.accounting();
  std::printf("flight        %s: %.1f s, IMU %.4g Hz (closed loop on the raw IMU)\n", a.flight.c_str(), duration,
              1.0 / o.imu_period_s);
  std::printf("map           %s\n", map_source.c_str());
  std::printf("compensation  %s\n", tl_source.c_str());
  std::printf("processed in  %.2f s (%.0fx real time; the engine alone, without the INS-only and CRLB references)\n",
              wall, duration / wall);
  printAccounting(acc);
  if (vworker) {
    vstats.print();
    std::printf("vision: %llu recorded position fixes after --fixes-until not used (the camera's fixes instead)\n",
                static_cast<unsigned long long>(recorded_fixes_dropped));
  }
  std::printf("accuracy      DRMS %.2f m, CEP50 %.2f m, CEP95 %.2f m, max %.2f m, final %.2f m, NEES(9) %.2f\n"
              "              INS alone DRMS %.2f m; CRLB DRMS %s m\n",
              ev.errors.drms(), ev.errors.cep(50), ev.errors.cep(95), ev.errors.max(), ev.errors.final(),
              ev.nees.mean(), ins_errors.drms(), jsonNumber(crlb_drms).c_str());
  std::ofstream j(a.out + "/summary.json");
  j << "{\n  \"flight\": \"" << a.flight << "\",\n" << evaluationJson(ev, acc, "  ")
    << ",\n  \"ins_drms_m\": " << jsonNumber(ins_errors.drms()) << ",\n  \"crlb_drms_m\": " << jsonNumber(crlb_drms)
    << ",\n  \"duration_s\": " << jsonNumber(duration)
    << ",\n  \"wall_s\": " << jsonNumber(wall) << ",\n  \"realtime_factor\": " << jsonNumber(duration / wall);
  if (vworker)
    j << ",\n  \"vision\": {\n" << vstats.json("    ") << ",\n    \"recorded_fixes_not_used\": " << recorded_fixes_dropped
      << "\n  }";
  j << "\n}\n";
  if (!j) fail(a.out + "/summary.json: write failed");
  std::printf("wrote %s/summary.json, %s/solution.h5 (%zu solutions), solution.csv, errors.csv, innovations.csv,\n"
              "truth.csv and map.csv; plot them with `magvis report %s`\n",
              a.out.c_str(), a.out.c_str(), (*output)->solutions(), a.out.c_str());
}

}  // namespace

void addRun(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Replay a recorded flight through the engine, in time order, and say how it was run.\n"
      "  magvis-flight files (`magvis simulate`): closed loop, the strapdown INS on the raw IMU aided by the\n"
      "    magnetometer (on the map), the barometer and position fixes.\n"
      "  MagNav.jl / SGL flat files with an INS solution (ins_lat, ins_lon, ins_alt, ins_roll/pitch/yaw and the\n"
      "    INS velocity): open loop on that INS. The convention is detected from the velocity datasets and\n"
      "    checked: MagNav.jl minimal files (ins_lat/ins_lon in degrees, ins_vn/ins_ve/ins_vd) or SGL files\n"
      "    (ins_lat/ins_lon in radians, ins_vn/ins_vw/ins_vu). --mode magnav runs MagNav.jl's own 18-state\n"
      "    EKF instead of magvis's filter (MagnavCompat, to compare with MagNav.jl).\n"
      "With the truth in the file, prints and writes the accuracy (OUT/summary.json) and the errors against it\n"
      "(OUT/errors.csv); writes the solution at every sample (OUT/solution.h5) and at 10 Hz (OUT/solution.csv),\n"
      "the magnetometer innovations (OUT/innovations.csv), the map (OUT/map.csv); `magvis report OUT` plots\n"
      "them. Every input sample is counted as fused or rejected by reason.");
  cmd->add_option("FLIGHT", a->flight, "Flight file (.h5): magvis-flight, or MagNav.jl/SGL flat with ins_*")->required();
  cmd->add_option("--mode", a->mode,
                  "auto (closed on raw IMU, open on an INS solution), closed, open, or magnav (MagNav.jl's EKF)")
      ->capture_default_str();
  cmd->add_option("-o,--output", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--config", a->flat.config,
                  "Filter configuration (YAML, `filter:` section: initial sigmas, bias models, noise, gate,\n"
                  "covariance propagation, IMU grade; docs/file-formats.md)");
  cmd->add_option("--map", a->map, "Anomaly map (.h5 or CSV folder); default: the one in the flight file");
  auto* tl = cmd->add_option("--tl", a->tl, "Tolles-Lawson coefficient file (from `magvis calibrate`)");
  cmd->add_option("--calibrate", a->calibrate, "Fit Tolles-Lawson coefficients on this segment t0:t1 [s] first")
      ->excludes(tl);
  cmd->add_option("--fixes-until", a->fixes_until_s, "Stop using position fixes after this time [s] (GNSS loss)");
  cmd->add_option("--mag-from", a->mag_from_s, "Start using the magnetometer at this time [s]");
  cmd->add_flag("--no-fixes", a->no_fixes, "Do not use position fixes");
  cmd->add_flag("--vision", a->vision,
                "magvis-flight files: re-render the flight's camera frames from its truth (its scenario's camera\n"
                "and imagery) and run them through the vision pipeline; their fixes replace the recorded ones\n"
                "after --fixes-until (OUT/vision.csv, a `vision` object in OUT/summary.json)");
  cmd->add_flag("--no-mag", a->no_mag, "Do not use the magnetometer");
  cmd->add_flag("--no-baro", a->no_baro, "Do not use the barometer");
  cmd->add_option("--mag", a->flat.mag, "Flat files: the compensated scalar magnetometer dataset")->capture_default_str();
  cmd->add_option("--core", a->flat.core,
                  "Flat files: core field to remove: auto (dataset igrf if present, else wmm), wmm, none (the data\n"
                  "are an anomaly), or a dataset name")
      ->capture_default_str();
  cmd->add_option("--diurnal", a->flat.diurnal, "Flat files: a measured temporal-variation dataset to subtract");
  cmd->add_option("--year", a->flat.year, "Flat files: decimal year for the WMM (with --core wmm)");
  cmd->add_option("--imu-grade", a->flat.imu_grade,
                  "Flat files: grade of the recorded INS for the error model: navigation (default), tactical,\n"
                  "consumer, perfect");
  cmd->add_option("--mag-noise", a->flat.mag_noise_nT,
                  "Flat files: magnetometer measurement 1-sigma incl. map error [nT] (default: the filter's 0.4 nT;\n"
                  "MagNav.jl's 1 nT with --mode magnav)");
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
