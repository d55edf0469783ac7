#pragma once
// The flight simulator: a scenario's flight plan flown by FlightSynthesizer at
// the IMU rate, and every sensor sampled from the truth with its own seeded
// random stream. Samples go to a SimulationSink in time order (the flight
// file writer, the MagNav.jl export, the engine, or a test).
//
// Scalar magnetometer (seed §2.1):  |B_main(p)| + anomaly(p, h) + FOGM temporal
//   variation + diurnal + aircraft + white noise; each term reported.
//   The anomaly is the map at the flight altitude (map stack, linear between
//   levels 100 m apart); the aircraft term is ĉ·B_ac of the vector aircraft
//   model driven by the true body field (equal to Tolles-Lawson with
//   tlCoefficientsOf() with per-sample differences Ḃ·dt); the field rate is the
//   analytic Ḃ_b = −ω_nb_b × B_b (the main field is fixed in NED over a flight:
//   its spatial and secular change is ~0.1 nT/s against thousands in turns).
// Fluxgate: main field in body axes + B_ac + bias + white noise, at the scalar
//   magnetometer's times.
// Barometer: true height + FOGM bias + white noise.
// Position fixes: truth + white noise (N, E, D), stamped at the exposure time,
//   available after the latency; none over water or forest or under cloud
//   (as configured), each outage reported with its reason.
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/ins/strapdown.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/sample/sample.hpp"
#include "magvis/sample/samples.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/crustal_truth.hpp"
#include "magvis/sim/flight_plan.hpp"
#include "magvis/sim/scenario.hpp"
#include "magvis/sim/sensors.hpp"
#include "magvis/sim/terrain.hpp"

namespace magvis::sim {

struct ScalarMagTerms {
  double main_nT = 0.0;      ///< |main field|
  double anomaly_nT = 0.0;   ///< crustal anomaly at the aircraft
  double temporal_nT = 0.0;  ///< FOGM temporal variation
  double diurnal_nT = 0.0;   ///< diurnal variation
  double aircraft_nT = 0.0;  ///< aircraft field along the Earth field
  double noise_nT = 0.0;     ///< white noise
};

/// A base station reading (BaseStationOptions): the total field at the
/// station; `variation_nT` is what it recorded of the temporal variation
/// (site_ratio × the aircraft's + the site difference), without main field
/// and noise (truth, for evaluation).
struct BaseStationSample {
  Time t;
  double value_nT = 0.0;
  double variation_nT = 0.0;
};

enum class FixOutageReason { kWater, kForest, kCloud };
const char* toString(FixOutageReason r);

/// Receives the simulated streams in time order; at one time: imu, truth,
/// baro, scalarMag, vectorMag, fix or fixOutage. Default: ignore.
class SimulationSink {
 public:
  virtual ~SimulationSink() = default;
  virtual void imu(const ImuSample& /*measured*/) {}
  /// Truth at the truth rate; `euler` = (roll, pitch, yaw) [rad]; `free_ins`
  /// the strapdown INS run on the measured IMU from the true initial state.
  virtual void truth(const TruthSample& /*t*/, const Vec3& /*euler*/, const ins::NavState& /*free_ins*/,
                     std::size_t /*leg*/) {}
  virtual void scalarMag(const ScalarMagSample& /*s*/, const ScalarMagTerms& /*terms*/) {}
  virtual void vectorMag(const VectorMagSample& /*s*/, const Vec3& /*earth_b_nT*/, const Vec3& /*aircraft_b_nT*/) {}
  virtual void baro(const BaroSample& /*s*/, double /*true_alt_m*/, double /*bias_m*/) {}
  /// A base station reading (base_station.enabled), just before the
  /// magnetometer sample of the same time.
  virtual void baseStation(const BaseStationSample& /*b*/) {}
  virtual void fix(const PositionFix& /*f*/) {}
  virtual void fixOutage(Time /*t*/, FixOutageReason /*r*/) {}
  /// A camera exposure (camera enabled) at the true state; frame `index`
  /// counts from 0. Render it with sim::FrameRenderer (any thread).
  virtual void cameraExposure(const CameraFrameInfo& /*f*/, const ins::NavState& /*truth*/) {}
};

/// Everything the simulation needs besides the options: loaded once.
struct SimulationWorld {
  Route route;
  mag::MainField main_field;
  std::shared_ptr<const mag::MapStack> maps;  ///< anomaly at altitude
  std::shared_ptr<const TerrainMap> terrain;  ///< land cover and clouds
  AircraftFieldModel aircraft;
  VecX tl_coefficients;    ///< equivalent Tolles-Lawson set (scalar_mag rate)
  std::string map_source;  ///< where the anomaly map came from
  /// The camera's frame renderer over the world the camera sees
  /// (camera.enabled; else null). Frames: render(truth, index) on any thread.
  std::shared_ptr<const FrameRenderer> camera;
  /// The reference imagery the vision aid matches against (camera.enabled):
  /// the camera's world itself, or another epoch of it (`imagery`).
  std::shared_ptr<const ProceduralImagery> reference;
  /// The crustal field the magnetometer measures when it is not the map
  /// (sim/magnetic_world.hpp); null: the map stack is the truth.
  std::shared_ptr<const CrustalTruth> crustal_truth;
};

/// Builds the world for a scenario around an anomaly map (read or synthesized
/// by the caller): the route, the map stack over the altitudes flown, the
/// terrain raster over the map's area, and (camera.enabled) the camera with its
/// reference imagery. Errors: route problems, a plan below the map altitude, a
/// main field that cannot be loaded, a camera that cannot be built (camera.<key>).
Result<SimulationWorld> buildWorld(const Scenario& s, const mag::Map& anomaly_map, const mag::MainField& field,
                                   const std::string& map_source,
                                   std::shared_ptr<const CrustalTruth> crustal_truth = nullptr);

struct SimulationSummary {
  double duration_s = 0.0;
  std::uint64_t imu = 0, truth = 0, scalar_mag = 0, vector_mag = 0, baro = 0, fixes = 0, camera_frames = 0;
  std::uint64_t base_station = 0;
  std::uint64_t outage_water = 0, outage_forest = 0, outage_cloud = 0;
  /// Time span [s] flown on each plan item (first and last IMU time on its
  /// legs); NaN for items not reached.
  std::vector<std::pair<double, double>> item_spans_s;
  bool stopped = false;  ///< simulate() was stopped (its `stop`) before the flight's end; duration_s is what was flown
};

/// The most IMU samples a simulation flies: 1e8 (a day at 1000 Hz is 8.6e7;
/// /imu alone is 64 bytes a sample, 6.4 GB).
constexpr double kMaxSimulationImuSamples = 1e8;
/// The check Simulation::create makes first, for callers that open files
/// before: an IMU rate within 0.001 .. 10000 Hz and a flight (the plan, or
/// duration_s when shorter) of at most kMaxSimulationImuSamples, the
/// estimate in the error.
Result<void> checkSimulationSize(const Scenario& s, const SimulationWorld& w);

/// The simulation one IMU tick at a time (simulate() runs it to the end).
/// The scenario and the world must outlive it.
class Simulation {
 public:
  /// Errors: a sensor rate that does not divide the IMU rate, a camera the
  /// world was built without, an IMU rate outside 0.001 .. 10000 Hz, a flight
  /// (the plan, or duration_s when shorter) of more than
  /// kMaxSimulationImuSamples IMU samples (the estimate in the error).
  static Result<std::unique_ptr<Simulation>> create(const Scenario& s, const SimulationWorld& w);
  ~Simulation();
  /// The next tick's samples into `sink`: the first call those at the start,
  /// each later one an IMU interval and the samples at its end; false (and
  /// nothing emitted) once the flight has ended. Errors: the flight leaves the
  /// anomaly map (with time and position).
  Result<bool> step(SimulationSink& sink);
  const SimulationSummary& summary() const;
  double elapsed_s() const;

 private:
  struct Impl;
  explicit Simulation(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The simulated flight as a SampleSource (sample/sample.hpp): each tick's
/// IMU sample, truth, aids and camera exposures, in the canonical order, a
/// tick at a time. The scenario and the world must outlive it.
class SimulatedSource : public SampleSource {
 public:
  static Result<std::unique_ptr<SimulatedSource>> create(const Scenario& s, const SimulationWorld& w);
  Result<std::optional<FlightItem>> next() override;
  const SimulationSummary& summary() const { return sim_->summary(); }

 private:
  explicit SimulatedSource(std::unique_ptr<Simulation> sim) : sim_(std::move(sim)) {}
  std::unique_ptr<Simulation> sim_;
  std::deque<FlightItem> pending_;
};

/// Runs the scenario. Fails (with time and position) if the flight leaves the
/// anomaly map, or if a sensor rate does not divide the IMU rate. `progress` is called with the fraction done, about
/// 100 times. `stop` is asked every 256 IMU ticks: true ends the flight there (summary.stopped; every tick begun is
/// emitted whole).
Result<SimulationSummary> simulate(const Scenario& s, const SimulationWorld& w, SimulationSink& sink,
                                   const std::function<void(double)>& progress = {},
                                   const std::function<bool()>& stop = {});

}  // namespace magvis::sim
