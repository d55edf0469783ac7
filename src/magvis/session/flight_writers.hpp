#pragma once
// The simulator's file writers (sim::SimulationSink): the magvis-flight file
// (layout: io/flight_file.hpp, docs/file-formats.md) and the MagNav.jl/SGL
// flat export, written as the simulation runs.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/partial_file.hpp"
#include "magvis/core/result.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/sim/flight_simulator.hpp"

namespace magvis::session {

/// Writes a simulation to a magvis-flight file as it runs, under
/// `<path>.partial` until finish() (core/partial_file.hpp).
class FlightFileWriter : public sim::SimulationSink {
 public:
  /// Creates the file with the scenario, the map, the terrain and the true
  /// Tolles-Lawson coefficients; the streams follow through the sink calls.
  static Result<std::unique_ptr<FlightFileWriter>> create(const std::string& path, const sim::Scenario& s,
                                                          const sim::SimulationWorld& w, const mag::Map& map);
  /// Flushes every stream and closes the file; the first write error (if
  /// any) since creation. `interrupted` empty: the file is renamed to its
  /// path; else it gets the root attributes complete = 0 and interrupted =
  /// `interrupted` and stays `<path>.partial`.
  Result<void> finish(const std::string& interrupted = "");
  /// The file as it is when finished: the path, or the partial one.
  const std::string& written() const { return written_; }

  void imu(const ImuSample& m) override;
  void truth(const TruthSample& t, const Vec3& euler, const ins::NavState& free_ins, std::size_t leg) override;
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& terms) override;
  void vectorMag(const VectorMagSample& s, const Vec3& earth_b_nT, const Vec3& aircraft_b_nT) override;
  void baro(const BaroSample& s, double true_alt_m, double bias_m) override;
  void baseStation(const sim::BaseStationSample& b) override;
  void fix(const PositionFix& f) override;
  void fixOutage(Time t, sim::FixOutageReason r) override;

 private:
  FlightFileWriter(PartialFile p, io::H5File f) : partial_(std::move(p)), file_(std::move(f)) {}
  void put(io::H5RowWriter& w, std::initializer_list<double> row);
  PartialFile partial_;
  std::optional<io::H5File> file_;
  std::string written_;
  std::unique_ptr<io::H5RowWriter> imu_, truth_, scalar_, vector_, baro_, fix_, fix_has_height_, outage_;
  std::unique_ptr<io::H5RowWriter> base_;  // /base_station, with base_station.enabled only
  Result<void> status_;
};

/// Writes the MagNav.jl/SGL flat layout (one row per scalar-magnetometer
/// sample): tt, lat, lon, alt [deg, deg, m], roll, pitch, yaw [deg], vn, ve, vd,
/// ins_lat, ins_lon, ins_alt, ins_roll, ins_pitch, ins_yaw, ins_vn, ins_ve,
/// ins_vd (the free-running INS), baro, mag_1_uc (raw scalar), mag_1_c (raw −
/// true aircraft field: perfect compensation), flux_a_x/y/z/t, igrf (|main
/// field|), diurnal (temporal + diurnal), line (leg index), dt. The truth must
/// be reported at every scalar-magnetometer time (truth rate a multiple of the
/// magnetometer rate); the barometer is held at its last sample.
class MagnavExportWriter : public sim::SimulationSink {
 public:
  static Result<std::unique_ptr<MagnavExportWriter>> create(const std::string& path, const sim::Scenario& s);
  /// Writes the file (io::writeFlatColumns); `complete` false: as `<path>.partial`.
  Result<void> finish(bool complete = true);

  void truth(const TruthSample& t, const Vec3& euler, const ins::NavState& free_ins, std::size_t leg) override;
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& terms) override;
  void vectorMag(const VectorMagSample& s, const Vec3& earth_b_nT, const Vec3& aircraft_b_nT) override;
  void baro(const BaroSample& s, double true_alt_m, double bias_m) override;

 private:
  MagnavExportWriter(std::string path, double dt) : path_(std::move(path)), dt_(dt) {}
  std::string path_;
  double dt_;
  std::vector<std::vector<double>> cols_;
  Result<void> status_;
  // The pieces of the current row, each with the time it belongs to.
  TruthSample truth_;
  Vec3 euler_ = Vec3::Zero();
  ins::NavState ins_;
  std::size_t leg_ = 0;
  bool have_truth_ = false;
  ScalarMagSample scalar_;
  sim::ScalarMagTerms terms_;
  bool have_scalar_ = false;
  double baro_ = 0.0;
};

/// The two writers side by side (either may be null).
class SinkPair : public sim::SimulationSink {
 public:
  SinkPair(sim::SimulationSink* a, sim::SimulationSink* b) : a_(a), b_(b) {}
  void imu(const ImuSample& m) override;
  void truth(const TruthSample& t, const Vec3& e, const ins::NavState& i, std::size_t leg) override;
  void scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& terms) override;
  void vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) override;
  void baro(const BaroSample& s, double t, double b) override;
  void baseStation(const sim::BaseStationSample& b) override;
  void fix(const PositionFix& f) override;
  void fixOutage(Time t, sim::FixOutageReason r) override;

 private:
  sim::SimulationSink* a_;
  sim::SimulationSink* b_;
};

}  // namespace magvis::session
