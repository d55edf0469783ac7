#pragma once
// Reads a magvis-flight file (io/flight_file.hpp) as a stream: every sample
// with its own timestamp, the truth (for evaluation only), in the canonical
// order of sample/sample.hpp, a block of rows of each stream at a time (a
// flight is never in memory whole: an hour at 400 Hz is ~100 MB of IMU rows).
// Opening reads what a run needs before its first sample (the header): the
// effective scenario as YAML text, the map, the row counts, the first and
// last IMU and truth rows and the highest truth height.
//
// Times are stored in seconds and rounded to whole nanoseconds (they were
// written as multiples of the IMU period, so the round trip is exact). A
// time that is not finite or beyond ±1e9 s is an error naming the file, the
// dataset and the row. The streams are merged as they are: rows out of time
// order within a stream are passed on in file order (the engine counts them
// as time reversals, or duplicates at the same time), never re-sorted. An
// IMU row's dt_s must be > 0, and its interval (t_s - dt_s .. t_s) may start
// at most half an interval before the end of the latest row before it (more
// is an error naming the rows and values: the intervals overlap).
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/sample/sample.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::io {

/// What a magvis-flight file holds besides its streams.
struct FlightHeader {
  std::string path;
  std::string scenario_yaml;    ///< the effective scenario it was simulated from (/scenario)
  std::optional<mag::Map> map;  ///< the anomaly map it carries (/map)
  std::size_t imu_rows = 0, truth_rows = 0, scalar_rows = 0, vector_rows = 0, baro_rows = 0, fix_rows = 0;
  std::optional<ImuSample> first_imu, last_imu;
  std::optional<TruthSample> first_truth, last_truth;
  double max_truth_h_m = 0.0;  ///< highest truth height (meaningful with truth rows)
};

/// The samples of a magvis-flight file, in the canonical order, read
/// `chunk_rows` rows of each stream at a time.
class FlightReader : public SampleSource {
 public:
  /// Opens the file and reads its header. Errors: not a magvis-flight file, a
  /// missing or ill-shaped stream (naming the file and the dataset), a bad
  /// /map, a bad /position_fix_has_height.
  static Result<std::unique_ptr<FlightReader>> open(const std::string& path, std::size_t chunk_rows = 4096);
  ~FlightReader() override;

  const FlightHeader& header() const { return header_; }
  /// The next sample or truth row; none at the end.
  Result<std::optional<FlightItem>> next() override;

 private:
  struct Impl;
  explicit FlightReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  FlightHeader header_;
};

/// The header of a magvis-flight file (FlightReader::open(path)->header()).
Result<FlightHeader> readFlightHeader(const std::string& path);

/// The anomaly map a magvis-flight file carries (/map).
Result<mag::Map> readFlightMap(const std::string& path);

}  // namespace magvis::io
