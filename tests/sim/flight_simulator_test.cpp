#include "magvis/sim/flight_simulator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "magvis/config/scenario_file.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/ins/nav_error.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

std::string scenarioPath() { return std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml"; }

Scenario defaultScenario() {
  auto s = config::readScenario(scenarioPath());
  EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
  return *s;
}

// The default scenario's first `duration_s`, IMU at 100 Hz, the truth at
// `truth_rate_Hz`, no camera.
Scenario shortFlight(double duration_s, double truth_rate_Hz) {
  Scenario s = defaultScenario();
  s.duration_s = duration_s;
  s.trajectory.rate_Hz = 100.0;
  s.truth_rate_Hz = truth_rate_Hz;
  s.camera.enabled = false;
  return s;
}

struct World {
  Scenario scenario;
  mag::Map map;
  SimulationWorld world;
};

World makeWorld(Scenario s) {
  auto m = mag::synthesizeMap(s.map.synthetic);
  EXPECT_TRUE(m.ok());
  auto w = buildWorld(s, *m, mag::MainField::dipoleFallback(), "synthetic");
  EXPECT_TRUE(w.ok()) << (w ? "" : w.error().message);
  return World{s, *m, *w};
}

// Collects everything (small scenarios only).
struct Recorder : SimulationSink {
  std::vector<ImuSample> imus;
  std::vector<TruthSample> truths;
  std::vector<ins::NavState> ins;
  std::vector<ScalarMagSample> scalars;
  std::vector<ScalarMagTerms> terms;
  std::vector<VectorMagSample> vectors;
  std::vector<Vec3> earth_b, aircraft_b;
  std::vector<BaroSample> baros;
  std::vector<double> baro_bias, baro_h;
  std::vector<PositionFix> fixes;
  std::vector<TruthSample> fix_truth;
  std::vector<std::pair<Time, FixOutageReason>> outages;
  TruthSample last_truth;
  void imu(const ImuSample& m) override { imus.push_back(m); }
  void truth(const TruthSample& t, const Vec3&, const ins::NavState& i, std::size_t) override {
    truths.push_back(t);
    ins.push_back(i);
    last_truth = t;
  }
  void scalarMag(const ScalarMagSample& s, const ScalarMagTerms& t) override {
    scalars.push_back(s);
    terms.push_back(t);
  }
  void vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) override {
    vectors.push_back(s);
    earth_b.push_back(e);
    aircraft_b.push_back(a);
  }
  std::vector<BaseStationSample> bases;
  void baseStation(const BaseStationSample& b) override { bases.push_back(b); }
  void baro(const BaroSample& b, double h, double bias) override {
    baros.push_back(b);
    baro_h.push_back(h);
    baro_bias.push_back(bias);
  }
  void fix(const PositionFix& f) override { fixes.push_back(f); }
  void fixOutage(Time t, FixOutageReason r) override { outages.emplace_back(t, r); }
};

}  // namespace

// The default scenario with a perfect IMU: our own strapdown mechanization
// run on the synthesized increments reproduces the truth to < 1 m after the
// whole flight (about an hour).
TEST(FlightSimulator, DefaultScenarioIsKinematicallyConsistent) {
  Scenario s = defaultScenario();
  s.imu.errors = ins::perfect();
  s.position_fix.enabled = false;
  const World w = makeWorld(s);
  struct Last : SimulationSink {
    TruthSample truth_;
    ins::NavState ins_;
    double worst = 0.0;
    void truth(const TruthSample& t, const Vec3&, const ins::NavState& i, std::size_t) override {
      truth_ = t;
      ins_ = i;
      ins::NavState tr;
      tr.t = t.t;
      tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
      tr.v_eb_n = t.v_eb_n;
      tr.q_n_b = t.q_n_b;
      const auto e = ins::navError(tr, i);
      worst = std::max(worst, e.dp_n.norm());
    }
  } sink;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = simulate(w.scenario, w.world, sink);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("default scenario: %.0f s of flight (%llu IMU samples) in %.1f s; worst INS error %.3f m\n",
              r->duration_s, static_cast<unsigned long long>(r->imu), wall, sink.worst);
  EXPECT_GT(r->duration_s, 3000.0);
  EXPECT_LT(r->duration_s, 4500.0);
  EXPECT_LT(sink.worst, 1.0);
}

}  // namespace magvis::sim

namespace magvis::sim {

// Camera exposures at camera.rate_Hz with the truth at the exposure; the other
// streams are the same with the camera on or off.
TEST(FlightSimulator, CameraExposuresAtTheirRateLeaveTheOtherStreamsAlone) {
  Scenario s = defaultScenario();
  s.duration_s = 12.0;
  s.camera.enabled = true;
  s.camera.rate_Hz = 2.0;
  struct Frames : SimulationSink {
    std::vector<CameraFrameInfo> frames;
    std::vector<ins::NavState> truths;
    std::vector<BaroSample> baros;
    std::vector<ScalarMagSample> scalars;
    std::vector<PositionFix> fixes;
    void cameraExposure(const CameraFrameInfo& f, const ins::NavState& t) override {
      frames.push_back(f);
      truths.push_back(t);
    }
    void baro(const BaroSample& b, double, double) override { baros.push_back(b); }
    void scalarMag(const ScalarMagSample& m, const ScalarMagTerms&) override { scalars.push_back(m); }
    void fix(const PositionFix& f) override { fixes.push_back(f); }
  };
  const World on = makeWorld(s);
  ASSERT_TRUE(on.world.camera);
  Frames a;
  auto ra = simulate(on.scenario, on.world, a);
  ASSERT_TRUE(ra) << ra.error().message;
  ASSERT_EQ(a.frames.size(), 25u);
  EXPECT_EQ(ra->camera_frames, 25u);
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].seq, i);
    EXPECT_EQ(a.frames[i].camera, 1u);
    EXPECT_EQ(a.frames[i].width, 640);
    EXPECT_EQ(a.frames[i].height, 480);
    EXPECT_DOUBLE_EQ(a.frames[i].exposure_s, 0.002);
    EXPECT_NEAR(a.frames[i].t.seconds(), 0.5 * static_cast<double>(i), 1e-9);
    EXPECT_EQ(a.truths[i].t, a.frames[i].t);
  }
  const RenderedFrame f = on.world.camera->render(a.truths[3], a.frames[3].seq);
  // The height over the ground under it (the scenario's relief: the DEM's).
  const auto& seen = *on.world.camera->reference();
  const Vec2 px = seen.georef().toPixel(a.truths[3].lla.lat_rad, a.truths[3].lla.lon_rad);
  EXPECT_NEAR(f.agl_m, a.truths[3].lla.h_m - seen.groundHeight(px.y(), px.x()), 2.0);
  EXPECT_NEAR(f.land_fraction + f.forest_fraction + f.water_fraction + f.cloud_fraction + f.outside_fraction, 1.0,
              1e-12);

  s.camera.enabled = false;
  const World off = makeWorld(s);
  EXPECT_FALSE(off.world.camera);
  Frames b;
  auto rb = simulate(off.scenario, off.world, b);
  ASSERT_TRUE(rb);
  EXPECT_TRUE(b.frames.empty());
  EXPECT_EQ(rb->camera_frames, 0u);
  ASSERT_EQ(a.baros.size(), b.baros.size());
  ASSERT_EQ(a.scalars.size(), b.scalars.size());
  ASSERT_EQ(a.fixes.size(), b.fixes.size());
  for (std::size_t i = 0; i < a.baros.size(); ++i) EXPECT_EQ(a.baros[i].alt_m, b.baros[i].alt_m);
  for (std::size_t i = 0; i < a.scalars.size(); ++i) EXPECT_EQ(a.scalars[i].value_nT, b.scalars[i].value_nT);
  for (std::size_t i = 0; i < a.fixes.size(); ++i) EXPECT_EQ(a.fixes[i].lat_rad, b.fixes[i].lat_rad);

  // A rate that does not divide the IMU rate is refused with its key.
  s.camera.enabled = true;
  s.camera.rate_Hz = 3.0;
  Frames c;
  auto rc = simulate(s, on.world, c);
  ASSERT_FALSE(rc);
  EXPECT_NE(rc.error().message.find("camera.rate_Hz 3 Hz must divide trajectory.rate_Hz 400 Hz"), std::string::npos)
      << rc.error().message;
}

}  // namespace magvis::sim

namespace magvis::sim {

// The simulated flight as a SampleSource: the same samples, truth and camera
// exposures as through a sink, in the canonical order (sample/sample.hpp).
TEST(SimulatedSource, GivesTheSinksSamplesInTheCanonicalOrder) {
  Scenario s = defaultScenario();
  s.duration_s = 6.0;
  s.camera.enabled = true;
  s.camera.rate_Hz = 1.0;
  const World w = makeWorld(s);
  struct All : SimulationSink {
    std::vector<SampleKey> keys;
    std::vector<ImuSample> imus;
    std::vector<PositionFix> fixes;
    std::size_t truths = 0;
    void imu(const ImuSample& m) override {
      keys.push_back(keyOfValue(m));
      imus.push_back(m);
    }
    void truth(const TruthSample& t, const Vec3&, const ins::NavState&, std::size_t) override {
      keys.push_back(keyOfValue(t));
      ++truths;
    }
    void scalarMag(const ScalarMagSample& m, const ScalarMagTerms&) override { keys.push_back(keyOfValue(m)); }
    void vectorMag(const VectorMagSample& m, const Vec3&, const Vec3&) override { keys.push_back(keyOfValue(m)); }
    void baro(const BaroSample& b, double, double) override { keys.push_back(keyOfValue(b)); }
    void fix(const PositionFix& f) override {
      keys.push_back(keyOfValue(f));
      fixes.push_back(f);
    }
    void cameraExposure(const CameraFrameInfo& f, const ins::NavState&) override { keys.push_back(keyOfValue(f)); }
  } sink;
  auto r = simulate(w.scenario, w.world, sink);
  ASSERT_TRUE(r) << r.error().message;

  auto src = SimulatedSource::create(w.scenario, w.world);
  ASSERT_TRUE(src) << src.error().message;
  std::vector<SampleKey> keys;
  std::size_t imu = 0, fix = 0, cameras = 0;
  for (;;) {
    auto item = (*src)->next();
    ASSERT_TRUE(item) << item.error().message;
    if (!*item) break;
    keys.push_back(keyOf(**item));
    if (const auto* sample = std::get_if<Sample>(&**item)) {
      if (const auto* m = std::get_if<ImuSample>(sample)) {
        ASSERT_LT(imu, sink.imus.size());
        EXPECT_EQ(m->dtheta_b, sink.imus[imu].dtheta_b);  // the same random streams
        EXPECT_EQ(m->dv_b, sink.imus[imu].dv_b);
        ++imu;
      }
      if (const auto* f = std::get_if<PositionFix>(sample)) {
        ASSERT_LT(fix, sink.fixes.size());
        EXPECT_EQ(f->lat_rad, sink.fixes[fix].lat_rad);
        ++fix;
      }
    } else if (std::holds_alternative<CameraFrameInfo>(**item)) {
      ++cameras;
    }
  }
  EXPECT_EQ(imu, sink.imus.size());
  EXPECT_EQ(imu, r->imu);
  EXPECT_EQ(fix, r->fixes);
  EXPECT_EQ(cameras, 7u);  // t = 0, 1, ..., 6 s
  ASSERT_EQ(keys.size(), sink.keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    EXPECT_TRUE(keys[i] == sink.keys[i]) << "item " << i;
    if (i > 0) {
      EXPECT_FALSE(keys[i] < keys[i - 1]) << "item " << i << " before the one ahead of it";
    }
  }
  EXPECT_EQ((*src)->summary().imu, r->imu);
}

}  // namespace magvis::sim

namespace magvis::sim {

// GIVEN the aircraft terms outside Tolles-Lawson (AircraftExtraField)
// THEN the drift is d·t, the load is on for its share of the time
//      (on / (on + off) means), and the quadratic term is Q (B ∘ B) / 50 000.
TEST(AircraftExtra, DriftLoadAndQuadraticTerms) {
  AircraftExtraOptions o;
  o.induced_quadratic.assign(9, 0.0);
  o.load_step_nT = {0.0, 0.0, 0.0};
  AircraftExtraField drift(o, 5);
  const Vec3 d = drift.at(7200.0, Vec3::Zero());
  EXPECT_NEAR(d.x(), 3.0, 1e-12);
  EXPECT_NEAR(d.y(), -2.0, 1e-12);
  EXPECT_NEAR(d.z(), 4.0, 1e-12);

  AircraftExtraOptions q;
  q.permanent_drift_nT_per_h.assign(3, 0.0);
  q.load_step_nT = {0.0, 0.0, 0.0};
  AircraftExtraField quad(q, 5);
  const Vec3 B(20000.0, -5000.0, 45000.0);
  const Vec3 e = quad.at(0.0, B);
  EXPECT_NEAR(e.x(), (2e-5 * 4e8 - 1e-5 * 2.025e9) / 5e4, 1e-9);
  EXPECT_NEAR(e.z(), (1e-5 * 4e8 + 3e-5 * 2.025e9) / 5e4, 1e-9);

  AircraftExtraOptions l;
  l.permanent_drift_nT_per_h.assign(3, 0.0);
  l.induced_quadratic.assign(9, 0.0);
  AircraftExtraField load(l, 9);
  double on = 0.0;
  const double dt = 1.0, T = 2e6;
  for (double t = 0.0; t < T; t += dt) {
    const Vec3 v = load.at(t, B);
    if (load.loadOn()) {
      EXPECT_NEAR(v.z(), 3.0, 1e-12);
      on += dt;
    } else {
      EXPECT_EQ(v.z(), 0.0);
    }
  }
  std::printf("load on %.4f of the time, %d switches\n", on / T, load.switches());
  EXPECT_NEAR(on / T, 120.0 / 420.0, 0.02);
  EXPECT_NEAR(load.switches(), 2.0 * T / 420.0, 0.1 * 2.0 * T / 420.0);
}

// GIVEN the default scenario flown for 600 s with and without aircraft_extra
// THEN the streams are equal but for the aircraft field, which differs by
//      exactly AircraftExtraField (same seed stream) at the body field
//      seen, in both magnetometers; the random streams are not shifted.
TEST(AircraftExtra, SimulatedFlightsDifferByTheExtraFieldAlone) {
  Scenario s = defaultScenario();
  s.duration_s = 600.0;
  s.trajectory.rate_Hz = 100.0;
  s.truth_rate_Hz = 10.0;
  s.camera.enabled = false;
  World plain = makeWorld(s);
  Recorder a;
  ASSERT_TRUE(simulate(plain.scenario, plain.world, a));
  s.aircraft_extra.enabled = true;
  World with = makeWorld(s);
  Recorder b;
  ASSERT_TRUE(simulate(with.scenario, with.world, b));
  ASSERT_EQ(a.scalars.size(), b.scalars.size());
  ASSERT_GT(a.scalars.size(), 5000u);
  AircraftExtraField ref(s.aircraft_extra, streamSeed(s.seed, 10));
  double worst = 0.0, rms = 0.0;
  for (std::size_t k = 0; k < a.scalars.size(); ++k) {
    ASSERT_EQ(a.earth_b[k], b.earth_b[k]);
    const Vec3 extra = ref.at(a.scalars[k].t.seconds(), a.earth_b[k]);
    worst = std::max(worst, (b.aircraft_b[k] - a.aircraft_b[k] - extra).norm());
    const double scalar = b.scalars[k].value_nT - a.scalars[k].value_nT;
    worst = std::max(worst, std::abs(scalar - a.earth_b[k].normalized().dot(extra)));
    EXPECT_EQ(a.terms[k].noise_nT, b.terms[k].noise_nT);
    rms += scalar * scalar;
  }
  rms = std::sqrt(rms / static_cast<double>(a.scalars.size()));
  std::printf("aircraft_extra: %.3f nT RMS on the scalar over 600 s, %d load switches\n", rms, ref.switches());
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(rms, 0.3);
}

}  // namespace magvis::sim

namespace magvis::sim {

// GIVEN the default scenario flown 300 s with clocks off the IMU ticks
// THEN every magnetometer and barometer stamp lies offset + jitter after its
//      tick (within [0, 0.9 period)), the scalar and the fluxgate share the
//      stamp, and the values are the truth at the stamp: the anomaly the map
//      gives at the truth interpolated between the ticks around it, the
//      barometer's true height likewise.
TEST(Clocks, SamplesOffTheTicksCarryTheTruthAtTheirOwnTime) {
  Scenario s = shortFlight(300.0, 100.0);
  s.clocks.enabled = true;
  World w = makeWorld(s);
  Recorder r;
  ASSERT_TRUE(simulate(w.scenario, w.world, r));
  ASSERT_GT(r.scalars.size(), 2900u);
  ASSERT_EQ(r.scalars.size(), r.vectors.size());
  const double T = 0.01;  // IMU period
  double sum = 0.0, ss = 0.0, worst_value = 0.0, worst_h = 0.0;
  // The truth row at or before t, by index (rows every T from t = 0).
  auto around = [&](Time t, double* f) {
    const double x = t.seconds() / T;
    const auto i = static_cast<std::size_t>(std::floor(x));
    *f = x - static_cast<double>(i);
    return i;
  };
  for (std::size_t k = 0; k < r.scalars.size(); ++k) {
    ASSERT_EQ(r.scalars[k].t, r.vectors[k].t);
    const double t = r.scalars[k].t.seconds();
    const double tick = std::round(t * 10.0) / 10.0;
    const double d = t - (t >= tick ? tick : tick - 0.1);
    ASSERT_GE(d, 0.0);
    ASSERT_LT(d, 0.09);
    sum += d;
    ss += d * d;
    double f = 0.0;
    const std::size_t i = around(r.scalars[k].t, &f);
    if (i + 1 >= r.truths.size()) continue;
    const TruthSample& a = r.truths[i];
    const TruthSample& b = r.truths[i + 1];
    const double lat = a.lat_rad + f * (b.lat_rad - a.lat_rad), lon = a.lon_rad + f * (b.lon_rad - a.lon_rad);
    const double h = a.h_m + f * (b.h_m - a.h_m);
    worst_value = std::max(
        worst_value,
        std::abs(r.terms[k].anomaly_nT - w.world.maps->at(lat, lon, h, mag::Interpolation::kBicubic).map.value_nT));
  }
  for (std::size_t k = 0; k < r.baros.size(); ++k) {
    double f = 0.0;
    const std::size_t i = around(r.baros[k].t, &f);
    if (i + 1 >= r.truths.size()) continue;
    const double h = r.truths[i].h_m + f * (r.truths[i + 1].h_m - r.truths[i].h_m);
    worst_h = std::max(worst_h, std::abs(r.baro_h[k] - h));
  }
  const double n = static_cast<double>(r.scalars.size());
  const double mean = sum / n, sd = std::sqrt(ss / n - mean * mean);
  std::printf("magnetometer delay after its tick: mean %.5f s, sd %.5f s; worst anomaly %.2e nT, height %.2e m\n", mean,
              sd, worst_value, worst_h);
  EXPECT_NEAR(mean, s.clocks.mag_offset_s, 1e-4);
  EXPECT_NEAR(sd, s.clocks.mag_jitter_s, 1e-4);
  EXPECT_LT(worst_value, 1e-6);
  EXPECT_LT(worst_h, 1e-6);
}

// GIVEN the default scenario for 20 minutes with the base station on (1 Hz,
//       site ratio 0.95, site difference 0.5 nT over 1800 s, noise 0.1 nT)
// WHEN it is simulated
// THEN there is one reading per second, each with the magnetometer sample of
//      its time; reading − main field at the station − recorded variation is
//      the white noise (sd 0.1 nT ± 10 %); the recorded variation less
//      0.95 × (temporal + diurnal) at the aircraft is the site difference (a
//      slow process within 4 σ); a scenario without the station has none, and
//      its magnetometer samples are unchanged by the station (own streams).
TEST(BaseStation, RecordsTheVariationAtItsSite) {
  Scenario s = shortFlight(1200.0, 10.0);
  s.base_station.enabled = false;
  Recorder off;
  {
    World w = makeWorld(s);
    ASSERT_TRUE(simulate(w.scenario, w.world, off));
  }
  EXPECT_TRUE(off.bases.empty());
  s.base_station.enabled = true;
  World w = makeWorld(s);
  Recorder r;
  ASSERT_TRUE(simulate(w.scenario, w.world, r));
  ASSERT_EQ(r.scalars.size(), off.scalars.size());
  for (std::size_t k = 0; k < r.scalars.size(); ++k) ASSERT_EQ(r.scalars[k].value_nT, off.scalars[k].value_nT) << k;
  ASSERT_NEAR(static_cast<double>(r.bases.size()), 1200.0, 1.0);
  const BaseStationOptions& b = s.base_station;
  const geo::Lla start{s.trajectory.start_lat_deg * constants::kDegToRad,
                       s.trajectory.start_lon_deg * constants::kDegToRad, 0.0};
  geo::Lla site = geo::nedToLla(Vec3(b.north_m, b.east_m, 0.0), start);
  site.h_m = b.alt_m;
  double n_ss = 0.0, worst_site = 0.0;
  std::size_t j = 0;
  for (const BaseStationSample& x : r.bases) {
    while (j < r.scalars.size() && r.scalars[j].t < x.t) ++j;
    ASSERT_LT(j, r.scalars.size());
    ASSERT_EQ(r.scalars[j].t, x.t);
    const double noise = x.value_nT - w.world.main_field.at(s.year, site).total_nT - x.variation_nT;
    n_ss += noise * noise;
    const double site_diff = x.variation_nT - b.site_ratio * (r.terms[j].temporal_nT + r.terms[j].diurnal_nT);
    worst_site = std::max(worst_site, std::abs(site_diff));
  }
  const double noise_sd = std::sqrt(n_ss / static_cast<double>(r.bases.size()));
  std::printf("base station: %zu readings, noise sd %.4f nT, largest site difference %.3f nT\n", r.bases.size(),
              noise_sd, worst_site);
  EXPECT_NEAR(noise_sd, b.noise_nT, 0.1 * b.noise_nT);
  EXPECT_GT(worst_site, 0.0);
  EXPECT_LT(worst_site, 4.0 * b.site_sigma_nT);
}

}  // namespace magvis::sim
