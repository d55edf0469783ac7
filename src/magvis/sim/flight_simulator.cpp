#include "magvis/sim/flight_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <random>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/sim/imu_error_sim.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

// Stream identifiers for streamSeed(): one per random source.
enum Stream : std::uint64_t {
  kStreamImu = 1,
  kStreamTemporal = 2,
  kStreamScalarNoise = 3,
  kStreamFluxNoise = 4,
  kStreamBaroBias = 5,
  kStreamBaroNoise = 6,
  kStreamFix = 7,
  kStreamCamera = 8,
  // 9: the survey's errors (sim/magnetic_world.cpp)
  kStreamAircraftExtra = 10,
  kStreamClocks = 11,
  kStreamBaseStation = 12,  // the site difference; its noise on streamSeed of that seed, 1
  kStreamSeason = 13,
  kStreamChange = 14,
  kStreamGeoref = 15,
  kStreamRelief = 16,
};

std::uint64_t seedOr(std::uint64_t seed, std::uint64_t master, std::uint64_t stream) {
  return seed != 0 ? seed : streamSeed(master, stream);
}

std::string fmt(double v, int prec = 6) {
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

std::int64_t divisor(double imu_rate, double rate) { return std::llround(imu_rate / rate); }

}  // namespace

const char* toString(FixOutageReason r) {
  switch (r) {
    case FixOutageReason::kWater: return "water";
    case FixOutageReason::kForest: return "forest";
    case FixOutageReason::kCloud: return "cloud";
  }
  return "?";
}

Result<SimulationWorld> buildWorld(const Scenario& s, const mag::Map& map, const mag::MainField& field,
                                   const std::string& map_source, std::shared_ptr<const CrustalTruth> crustal_truth) {
  auto route = planRoute(s.trajectory);
  if (!route) return route.error();
  SimulationWorld w{*route, field, nullptr, nullptr, {}, {}, map_source, nullptr, nullptr, std::move(crustal_truth)};

  // Map levels over the altitudes flown.
  double lo = s.trajectory.start_alt_m, hi = lo;
  for (const auto& leg : route->legs) {
    lo = std::min(lo, leg.alt_m);
    hi = std::max(hi, leg.alt_m);
  }
  const double map_alt = map.grid().alt_m;
  if (lo < map_alt - 1.0)
    return Error{"trajectory: the plan flies down to " + fmt(lo) + " m, below the anomaly map's altitude " +
                 fmt(map_alt) + " m (" + map_source +
                 "); the simulator does not continue maps downward: use a map at or below the lowest altitude"};
  std::vector<double> levels = s.map.levels_m;
  if (levels.empty())
    for (double a = map_alt; a < hi + 200.0; a += 100.0) levels.push_back(a);
  if (std::find(levels.begin(), levels.end(), map_alt) == levels.end()) levels.push_back(map_alt);
  auto stack = mag::MapStack::build(map, levels);
  if (!stack) return Error{map_source + ": " + stack.error().message};
  w.maps = std::make_shared<const mag::MapStack>(std::move(*stack));

  // Terrain over the map's area.
  const mag::MapGrid& g = map.grid();
  const Vec2 sw = route->frame.toNe(g.lat0_rad, g.lon0_rad);
  const Vec2 ne = route->frame.toNe(map.latMax(), map.lonMax());
  w.terrain = std::make_shared<const TerrainMap>(route->frame, sw.x(), sw.y(), ne.x() - sw.x(), ne.y() - sw.y(),
                                                 s.terrain);

  if (s.camera.enabled) {
    auto cam = cameraOf(s.camera);
    if (!cam) return cam.error();
    ReferenceImageryOptions ro;
    ro.gsd_m = s.camera.reference_gsd_m;
    ro.tile_px = s.camera.tile_px;
    ro.terrain_h_m = s.camera.terrain_h_m;
    ro.seed = s.camera.reference_seed;
    if (!(ro.gsd_m > 0.0)) return Error{"camera.reference_gsd_m = " + fmt(ro.gsd_m) + ": must be > 0 [m/pixel]"};
    if (ro.tile_px < 16) return Error{"camera.tile_px = " + std::to_string(ro.tile_px) + ": must be >= 16 [pixels]"};
    // The reference orthophoto's epoch and the camera world's (docs/vision.md, "Two epochs").
    const ImageryWorldOptions& iw = s.imagery;
    if (iw.relief.enabled) {
      ro.relief.amplitude_m = iw.relief.amplitude_m;
      ro.relief.scale_m = iw.relief.scale_m;
      ro.relief.seed = seedOr(iw.relief.seed, s.seed, kStreamRelief);
    }
    ro.building_height_m = iw.sun.building_height_m;
    ro.tree_height_m = iw.sun.tree_height_m;
    ReferenceImageryOptions wo = ro;  // the camera's world
    if (iw.sun.enabled) {
      ro.epoch.sun_azimuth_deg = iw.sun.reference_azimuth_deg;
      ro.epoch.sun_elevation_deg = iw.sun.reference_elevation_deg;
      wo.epoch.sun_azimuth_deg = iw.sun.camera_azimuth_deg;
      wo.epoch.sun_elevation_deg = iw.sun.camera_elevation_deg;
    }
    if (iw.sensor.enabled) {
      ro.epoch.gamma = iw.sensor.gamma;
      ro.epoch.invert = iw.sensor.invert;
      ro.epoch.blur_px = iw.sensor.blur_px;
      ro.epoch.jpeg_quality = iw.sensor.jpeg_quality;
      wo.gsd_m = iw.sensor.camera_gsd_m;
      wo.tile_px = std::max(ro.tile_px, static_cast<int>(std::lround(ro.tile_px * ro.gsd_m / wo.gsd_m)));
    }
    if (iw.georef.enabled) {
      ro.epoch.georef_sigma_m = iw.georef.sigma_m;
      ro.epoch.georef_block_m = iw.georef.block_m;
      ro.epoch.georef_seed = seedOr(iw.georef.seed, s.seed, kStreamGeoref);
    }
    if (iw.season.enabled) {
      wo.epoch.seed = seedOr(iw.season.seed, s.seed, kStreamSeason);
      wo.epoch.parcel_change = iw.season.parcel_change;
    }
    if (iw.change.enabled) {
      wo.epoch.change_seed = seedOr(iw.change.seed, s.seed, kStreamChange);
      wo.epoch.change_fraction = iw.change.fraction;
      wo.epoch.change_cell_m = iw.change.cell_m;
    }
    wo.relief.buildings = iw.relief.enabled && iw.relief.buildings;
    auto reference = std::make_shared<const ProceduralImagery>(w.terrain, ro);
    const bool same = !(iw.sun.enabled || iw.sensor.enabled || iw.georef.enabled || iw.season.enabled ||
                        iw.change.enabled || wo.relief.buildings);
    // The camera world's tiles are larger when drawn finer; keep about the same memory.
    wo.cache_tiles = std::max(16, static_cast<int>(ro.cache_tiles * (static_cast<double>(ro.tile_px) * ro.tile_px) /
                                                   (static_cast<double>(wo.tile_px) * wo.tile_px)));
    auto seen = same ? reference : std::make_shared<const ProceduralImagery>(w.terrain, wo);
    w.reference = reference;
    w.camera = std::make_shared<const FrameRenderer>(*cam, std::move(seen), s.camera,
                                                     streamSeed(s.seed, kStreamCamera));
  }

  const ScalarMagOptions& m = s.scalar_mag;
  w.aircraft.permanent_nT = Vec3(m.aircraft_permanent_nT[0], m.aircraft_permanent_nT[1], m.aircraft_permanent_nT[2]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      w.aircraft.induced(i, j) = m.aircraft_induced[static_cast<std::size_t>(3 * i + j)];
      w.aircraft.eddy_s(i, j) = m.aircraft_eddy_s[static_cast<std::size_t>(3 * i + j)];
    }
  w.tl_coefficients = tlCoefficientsOf(w.aircraft, 50000.0, m.rate_Hz);
  return w;
}

struct Simulation::Impl {
  Impl(const Scenario& sc, const SimulationWorld& wo)
      : s(sc),
        w(wo),
        to(sc.trajectory),
        synth(wo.route, sc.trajectory),
        imu_err(sc.imu.errors, streamSeed(sc.seed, kStreamImu)),
        free_ins(synth.truth()),
        temporal(sc.scalar_mag.temporal_fogm_sigma_nT, sc.scalar_mag.temporal_fogm_tau_s,
                 streamSeed(sc.seed, kStreamTemporal)),
        baro_bias(sc.baro.fogm_sigma_m, sc.baro.fogm_tau_s, streamSeed(sc.seed, kStreamBaroBias)),
        rng_scalar(streamSeed(sc.seed, kStreamScalarNoise)),
        rng_flux(streamSeed(sc.seed, kStreamFluxNoise)),
        rng_baro(streamSeed(sc.seed, kStreamBaroNoise)),
        rng_fix(streamSeed(sc.seed, kStreamFix)),
        flux_bias(sc.fluxgate.bias_nT[0], sc.fluxgate.bias_nT[1], sc.fluxgate.bias_nT[2]),
        extra(sc.aircraft_extra,
              sc.aircraft_extra.seed != 0 ? sc.aircraft_extra.seed : streamSeed(sc.seed, kStreamAircraftExtra)),
        rng_clock(sc.clocks.seed != 0 ? sc.clocks.seed : streamSeed(sc.seed, kStreamClocks)),
        base_site(sc.base_station.site_sigma_nT, sc.base_station.site_tau_s, baseSeed(sc)),
        rng_base(streamSeed(baseSeed(sc), 1)) {}

  static std::uint64_t baseSeed(const Scenario& sc) {
    return sc.base_station.seed != 0 ? sc.base_station.seed : streamSeed(sc.seed, kStreamBaseStation);
  }

  const Scenario& s;
  const SimulationWorld& w;
  const TrajectoryOptions& to;
  FlightSynthesizer synth;
  ImuErrorSimulator imu_err;
  ins::Strapdown free_ins;
  std::int64_t n_mag = 1, n_baro = 1, n_fix = 1, n_truth = 1, n_cam = 1;
  double dt_mag = 0.0, dt_baro = 0.0;
  Fogm temporal, baro_bias;
  std::mt19937_64 rng_scalar, rng_flux, rng_baro, rng_fix;
  std::normal_distribution<double> n01{0.0, 1.0};
  Vec3 flux_bias;
  AircraftExtraField extra;
  std::mt19937_64 rng_clock;
  Fogm base_site;                                       // the base station's site difference
  std::mt19937_64 rng_base;                             // its noise
  std::normal_distribution<double> n01_base{0.0, 1.0};  // its own: a distribution caches draws
  std::optional<double> base_last_s;                    // the time of its last reading
  ins::NavState prev_truth;                             // the truth at the previous tick (clocks)
  std::optional<Time> mag_due, baro_due;                // samples taken between ticks, not yet emitted
  bool mag_due_first = false, baro_due_first = false;
  SimulationSummary sum;
  ImuSample ideal;  // the last ideal increments (truth of the IMU)
  std::int64_t k = 0;
  bool started = false, ended = false;

  // The sample delay after its tick (clocks.enabled; else 0): offset plus
  // jitter, within [0, 0.9 period).
  double clockDelay(double offset_s, double jitter_s, double period_s) {
    if (!s.clocks.enabled) return 0.0;
    return std::clamp(offset_s + jitter_s * n01(rng_clock), 0.0, 0.9 * period_s);
  }

  // The truth at time t between the previous tick and this one.
  ins::NavState interpolated(Time t) const {
    const ins::NavState& b = synth.truth();
    const double span = (b.t - prev_truth.t).seconds();
    const double f = span > 0.0 ? std::clamp((t - prev_truth.t).seconds() / span, 0.0, 1.0) : 1.0;
    ins::NavState x = b;
    x.t = t;
    x.lla.lat_rad = prev_truth.lla.lat_rad + f * (b.lla.lat_rad - prev_truth.lla.lat_rad);
    x.lla.lon_rad = prev_truth.lla.lon_rad + f * (b.lla.lon_rad - prev_truth.lla.lon_rad);
    x.lla.h_m = prev_truth.lla.h_m + f * (b.lla.h_m - prev_truth.lla.h_m);
    x.v_eb_n = prev_truth.v_eb_n + f * (b.v_eb_n - prev_truth.v_eb_n);
    x.q_n_b = prev_truth.q_n_b.slerp(f, b.q_n_b);
    return x;
  }

  void emitBaro(SimulationSink& sink, const ins::NavState& tr, bool first) {
    const double bias = first ? baro_bias.value() : baro_bias.step(dt_baro);
    sink.baro(BaroSample{tr.t, tr.lla.h_m + bias + s.baro.noise_m * n01(rng_baro)}, tr.lla.h_m, bias);
    ++sum.baro;
  }

  // The scalar and vector magnetometers' samples at the truth `tr` (their
  // stamp tr.t); `first`: the first sample (the temporal variation's start).
  Result<void> emitMag(SimulationSink& sink, const ins::NavState& tr, bool first) {
    const Mat3 C_n_b = tr.q_n_b.toRotationMatrix();
    const mag::MainFieldValue B = w.main_field.at(s.year, tr.lla);
    const Vec3 B_b = mag::toBody(B.B_n_nT, C_n_b);
    const Vec3 Bdot_b = -synth.w_nb_b().cross(B_b);  // the main field is fixed in NED over a flight
    Vec3 B_ac = w.aircraft.field(B_b, Bdot_b);
    if (s.aircraft_extra.enabled) B_ac += extra.at(tr.t.seconds(), B_b);
    // The ideal world's field is the map stack read as the navigator reads it
    // (bicubic, filter/measurements.hpp).
    const mag::StackSample a = w.maps->at(tr.lla.lat_rad, tr.lla.lon_rad, tr.lla.h_m, mag::Interpolation::kBicubic);
    if (!a.valid)
      return Error{"the flight leaves the anomaly map (" + w.map_source + ") at t = " + fmt(tr.t.seconds()) +
                   " s, lat " + fmt(tr.lla.lat_rad * c::kRadToDeg, 9) + " deg, lon " +
                   fmt(tr.lla.lon_rad * c::kRadToDeg, 9) + " deg, " + fmt(tr.lla.h_m) +
                   " m: enlarge the map or move the flight plan"};
    ScalarMagTerms terms;
    terms.main_nT = B.total_nT;
    terms.anomaly_nT = a.map.value_nT;
    if (w.crustal_truth) {
      terms.anomaly_nT = w.crustal_truth->at(tr.lla.lat_rad, tr.lla.lon_rad, tr.lla.h_m);
      if (!std::isfinite(terms.anomaly_nT))
        return Error{"the flight leaves the crustal truth (" + w.map_source + ") at t = " + fmt(tr.t.seconds()) +
                     " s, " + fmt(tr.lla.h_m) + " m"};
    }
    terms.temporal_nT = first ? temporal.value() : temporal.step(dt_mag);
    const double ph = s.scalar_mag.diurnal_phase_deg * c::kDegToRad;
    terms.diurnal_nT = s.scalar_mag.diurnal_amplitude_nT *
                       std::sin(2.0 * c::kPi * tr.t.seconds() / s.scalar_mag.diurnal_period_s + ph);
    terms.aircraft_nT = B_b.normalized().dot(B_ac);
    terms.noise_nT = s.scalar_mag.noise_nT * n01(rng_scalar);
    const double value = terms.main_nT + terms.anomaly_nT + terms.temporal_nT + terms.diurnal_nT + terms.aircraft_nT +
                         terms.noise_nT;
    emitBaseStation(sink, tr.t, terms.temporal_nT + terms.diurnal_nT);
    sink.scalarMag(ScalarMagSample{tr.t, value, 1}, terms);
    const Vec3 noise(n01(rng_flux), n01(rng_flux), n01(rng_flux));
    sink.vectorMag(VectorMagSample{tr.t, B_b + B_ac + flux_bias + s.fluxgate.noise_nT * noise, 1}, B_b, B_ac);
    ++sum.scalar_mag;
    ++sum.vector_mag;
    return {};
  }

  // A base station reading with the magnetometer sample at t, once per base
  // period (the first magnetometer sample at or after each base tick).
  void emitBaseStation(SimulationSink& sink, Time t, double variation_nT) {
    const BaseStationOptions& b = s.base_station;
    if (!b.enabled) return;
    const double ts = t.seconds(), period = 1.0 / b.rate_Hz;
    if (base_last_s && std::floor(ts / period) == std::floor(*base_last_s / period)) return;
    const double site = base_last_s ? base_site.step(ts - *base_last_s) : base_site.value();
    base_last_s = ts;
    if (!base_lla) base_lla = geo::nedToLla(Vec3(b.north_m, b.east_m, 0.0), route0());
    geo::Lla at = *base_lla;
    at.h_m = b.alt_m;
    BaseStationSample r;
    r.t = t;
    r.variation_nT = b.site_ratio * variation_nT + site;
    r.value_nT = w.main_field.at(s.year, at).total_nT + r.variation_nT + b.noise_nT * n01_base(rng_base);
    sink.baseStation(r);
    ++sum.base_station;
  }
  std::optional<geo::Lla> base_lla;
  // The flight's start (the origin of the plan's north/east offsets).
  geo::Lla route0() const {
    return geo::Lla{to.start_lat_deg * c::kDegToRad, to.start_lon_deg * c::kDegToRad, to.start_alt_m};
  }

  // The samples of tick k (after the IMU sample that ends at it).
  Result<void> emitAt(SimulationSink& sink) {
    const ins::NavState& tr = synth.truth();
    const Vec3 euler = synth.truthEuler();
    if (k % n_truth == 0) {
      TruthSample ts{tr.t, tr.lla.lat_rad, tr.lla.lon_rad, tr.lla.h_m, tr.v_eb_n, tr.q_n_b, Vec3::Zero(), Vec3::Zero()};
      if (k > 0) {
        ts.f_ib_b = ideal.dv_b / ideal.dt.seconds();
        ts.w_ib_b = ideal.dtheta_b / ideal.dt.seconds();
      }
      sink.truth(ts, euler, free_ins.state(), synth.legIndex());
      ++sum.truth;
    }
    // Aids due between the previous tick and this one (clocks.enabled):
    // their values at their own times, between the two ticks.
    if (mag_due && tr.t >= *mag_due) {
      if (auto r = emitMag(sink, interpolated(*mag_due), mag_due_first); !r) return r;
      mag_due.reset();
    }
    if (baro_due && tr.t >= *baro_due) {
      emitBaro(sink, interpolated(*baro_due), baro_due_first);
      baro_due.reset();
    }
    if (k % n_baro == 0) {
      const double d = clockDelay(s.clocks.baro_offset_s, s.clocks.baro_jitter_s, dt_baro);
      if (d == 0.0) {
        emitBaro(sink, tr, k == 0);
      } else {
        baro_due = tr.t + Time::fromSeconds(d);
        baro_due_first = k == 0;
      }
    }
    if (k % n_mag == 0) {
      const double d = clockDelay(s.clocks.mag_offset_s, s.clocks.mag_jitter_s, dt_mag);
      if (d == 0.0) {
        if (auto r = emitMag(sink, tr, k == 0); !r) return r;
      } else {
        mag_due = tr.t + Time::fromSeconds(d);
        mag_due_first = k == 0;
      }
    }
    if (s.position_fix.enabled && k % n_fix == 0) {
      const TerrainClass tc = w.terrain->at(tr.lla.lat_rad, tr.lla.lon_rad);
      const PositionFixOptions& fo = s.position_fix;
      // Draw the noise whatever happens, so an outage does not shift later fixes.
      const Vec3 e(fo.sigma_m * n01(rng_fix), fo.sigma_m * n01(rng_fix), fo.sigma_vertical_m * n01(rng_fix));
      if (fo.outage_over_water && tc == TerrainClass::kWater) {
        sink.fixOutage(tr.t, FixOutageReason::kWater);
        ++sum.outage_water;
      } else if (fo.outage_over_forest && tc == TerrainClass::kForest) {
        sink.fixOutage(tr.t, FixOutageReason::kForest);
        ++sum.outage_forest;
      } else if (fo.outage_under_cloud && w.terrain->cloudAt(tr.lla.lat_rad, tr.lla.lon_rad)) {
        sink.fixOutage(tr.t, FixOutageReason::kCloud);
        ++sum.outage_cloud;
      } else {
        const geo::Lla p = geo::nedToLla(e, tr.lla);
        PositionFix f;
        f.t = tr.t;
        f.available = tr.t + Time::fromSeconds(fo.latency_s);
        f.lat_rad = p.lat_rad;
        f.lon_rad = p.lon_rad;
        f.h_m = p.h_m;
        f.cov_ned_m2 = Vec3(fo.sigma_m * fo.sigma_m, fo.sigma_m * fo.sigma_m, fo.sigma_vertical_m * fo.sigma_vertical_m)
                           .asDiagonal();
        sink.fix(f);
        ++sum.fixes;
      }
    }
    if (s.camera.enabled && k % n_cam == 0) {
      const vision::Intrinsics& ki = w.camera->camera().intrinsics();
      sink.cameraExposure(CameraFrameInfo{tr.t, sum.camera_frames, 1, ki.width, ki.height, 0.002}, tr);
      ++sum.camera_frames;
    }
    return {};
  }
};

Result<void> checkSimulationSize(const Scenario& s, const SimulationWorld& w) {
  const TrajectoryOptions& to = s.trajectory;
  // The flight's IMU samples, estimated before any is written: a plan or a
  // duration_s of years, or a rate beyond the reader's bound, would write for ever.
  if (!(to.rate_Hz >= 1e-3 && to.rate_Hz <= 1e4))
    return Error{"trajectory.rate_Hz " + fmt(to.rate_Hz) + " Hz: expected 0.001 .. 10000 Hz"};
  const double plan_s = w.route.estimatedDuration_s();
  const double flight_s = s.duration_s > 0.0 ? std::min(s.duration_s, plan_s) : plan_s;
  if (!(flight_s * to.rate_Hz <= kMaxSimulationImuSamples))
    return Error{"the simulation would fly " + fmt(flight_s) + " s (" +
                 (s.duration_s > 0.0 && s.duration_s < plan_s ? "duration_s" : "the flight plan") + ") at " +
                 fmt(to.rate_Hz) + " Hz (trajectory.rate_Hz): " + fmt(flight_s * to.rate_Hz) + " IMU samples, about " +
                 fmt(flight_s * to.rate_Hz * 64e-9) + " GB of /imu alone; at most " + fmt(kMaxSimulationImuSamples) +
                 " IMU samples are simulated"};
  return {};
}

Result<std::unique_ptr<Simulation>> Simulation::create(const Scenario& s, const SimulationWorld& w) {
  const TrajectoryOptions& to = s.trajectory;
  // The scenario reader checks this too; a scenario built in code may not have been read.
  std::vector<std::pair<double, const char*>> rates{{s.scalar_mag.rate_Hz, "scalar_mag.rate_Hz"},
                                                    {s.baro.rate_Hz, "baro.rate_Hz"},
                                                    {s.position_fix.rate_Hz, "position_fix.rate_Hz"},
                                                    {s.truth_rate_Hz, "truth_rate_Hz"}};
  if (s.camera.enabled) rates.emplace_back(s.camera.rate_Hz, "camera.rate_Hz");
  for (auto [rate, name] : rates) {
    const double ratio = to.rate_Hz / rate;
    if (!(rate > 0.0) || ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9)
      return Error{std::string(name) + " " + fmt(rate) + " Hz must divide trajectory.rate_Hz " + fmt(to.rate_Hz) +
                   " Hz into a whole number of IMU samples"};
  }
  if (s.camera.enabled && !w.camera)
    return Error{"camera.enabled: the world was built without the camera (buildWorld)"};
  if (auto r = checkSimulationSize(s, w); !r) return r.error();
  auto impl = std::make_unique<Impl>(s, w);
  impl->n_mag = divisor(to.rate_Hz, s.scalar_mag.rate_Hz);
  impl->n_baro = divisor(to.rate_Hz, s.baro.rate_Hz);
  impl->n_fix = divisor(to.rate_Hz, s.position_fix.rate_Hz);
  impl->n_truth = divisor(to.rate_Hz, s.truth_rate_Hz);
  impl->n_cam = s.camera.enabled ? divisor(to.rate_Hz, s.camera.rate_Hz) : 1;
  impl->dt_mag = 1.0 / s.scalar_mag.rate_Hz;
  impl->dt_baro = 1.0 / s.baro.rate_Hz;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  impl->sum.item_spans_s.assign(to.items.size(), {nan, nan});
  return std::unique_ptr<Simulation>(new Simulation(std::move(impl)));
}

Simulation::Simulation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Simulation::~Simulation() = default;

Result<bool> Simulation::step(SimulationSink& sink) {
  Impl& m = *impl_;
  if (m.ended) return false;
  if (!m.started) {
    m.started = true;
    if (auto r = m.emitAt(sink); !r) return r.error();
    return true;
  }
  if (m.synth.done() || (m.s.duration_s > 0.0 && m.synth.elapsed_s() >= m.s.duration_s - 1e-9)) {
    m.ended = true;
    m.sum.duration_s = m.synth.elapsed_s();
    return false;
  }
  m.prev_truth = m.synth.truth();
  m.ideal = m.synth.next();
  const ImuSample measured = m.imu_err.corrupt(m.ideal);
  ++m.k;
  m.free_ins.step(measured);
  sink.imu(measured);
  ++m.sum.imu;
  if (m.synth.legIndex() < m.w.route.legs.size()) {
    auto& span = m.sum.item_spans_s[m.w.route.legs[m.synth.legIndex()].item];
    if (std::isnan(span.first)) span.first = m.synth.elapsed_s();
    span.second = m.synth.elapsed_s();
  }
  if (auto r = m.emitAt(sink); !r) return r.error();
  return true;
}

const SimulationSummary& Simulation::summary() const { return impl_->sum; }
double Simulation::elapsed_s() const { return impl_->synth.elapsed_s(); }

Result<SimulationSummary> simulate(const Scenario& s, const SimulationWorld& w, SimulationSink& sink,
                                   const std::function<void(double)>& progress, const std::function<bool()>& stop) {
  auto sim = Simulation::create(s, w);
  if (!sim) return sim.error();
  const double est = s.duration_s > 0.0 ? s.duration_s : std::max(1.0, w.route.estimatedDuration_s());
  double next_progress = 0.0;
  for (std::uint64_t tick = 0;; ++tick) {
    if (stop && tick % 256 == 0 && stop()) {
      SimulationSummary sum = (*sim)->summary();
      sum.duration_s = (*sim)->elapsed_s();
      sum.stopped = true;
      return sum;
    }
    auto more = (*sim)->step(sink);
    if (!more) return more.error();
    if (!*more) break;
    if (progress && (*sim)->elapsed_s() >= next_progress) {
      progress(std::min(1.0, (*sim)->elapsed_s() / est));
      next_progress += est / 100.0;
    }
  }
  if (progress) progress(1.0);
  return (*sim)->summary();
}

namespace {

// Gathers one tick's samples for SimulatedSource, in the order they come
// (the canonical order: imu, truth, baro, scalar, vector, fix, camera).
struct TickBuffer : SimulationSink {
  std::deque<FlightItem>* out = nullptr;
  void imu(const ImuSample& m) override { out->emplace_back(Sample(m)); }
  void truth(const TruthSample& t, const Vec3&, const ins::NavState&, std::size_t) override { out->emplace_back(t); }
  void scalarMag(const ScalarMagSample& s, const ScalarMagTerms&) override { out->emplace_back(Sample(s)); }
  void vectorMag(const VectorMagSample& s, const Vec3&, const Vec3&) override { out->emplace_back(Sample(s)); }
  void baro(const BaroSample& b, double, double) override { out->emplace_back(Sample(b)); }
  void fix(const PositionFix& f) override { out->emplace_back(Sample(f)); }
  void cameraExposure(const CameraFrameInfo& f, const ins::NavState&) override { out->emplace_back(f); }
};

}  // namespace

Result<std::unique_ptr<SimulatedSource>> SimulatedSource::create(const Scenario& s, const SimulationWorld& w) {
  auto sim = Simulation::create(s, w);
  if (!sim) return sim.error();
  return std::unique_ptr<SimulatedSource>(new SimulatedSource(std::move(*sim)));
}

Result<std::optional<FlightItem>> SimulatedSource::next() {
  while (pending_.empty()) {
    TickBuffer b;
    b.out = &pending_;
    auto more = sim_->step(b);
    if (!more) return more.error();
    if (!*more) return std::optional<FlightItem>{};
  }
  std::optional<FlightItem> item = std::move(pending_.front());
  pending_.pop_front();
  return item;
}

}  // namespace magvis::sim
