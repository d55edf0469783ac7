#pragma once
// The files of a run's output folder, as `magvis report` reads them
// (docs/file-formats.md): solution.h5 and solution.csv, errors.csv and
// truth.csv (with the truth), innovations.csv, map.csv.
//
// A run folder is consistent (docs/file-formats.md, "Run folders"): every
// file is written under `<name>.partial` and renamed when it is complete
// (core/partial_file.hpp); summary.json is written last, by the command, and
// is the mark of a finished run ("complete": false when it was stopped
// early). clearRunOutputs() removes the files of an earlier run before a run
// writes any, so an old summary.json never stands beside new data.
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "magvis/core/partial_file.hpp"
#include "magvis/core/result.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/io/solution_writer.hpp"

namespace magvis::session {

/// The names a run writes into its folder (summary.json first: the mark).
const std::vector<std::string>& runOutputNames();
/// Removes the files (and partial files) of an earlier run from `dir`:
/// summary.json first, then the data files, montecarlo.json and the plots of
/// `magvis report`. Other files are left alone. Errors name the file.
Result<void> clearRunOutputs(const std::string& dir);

class RunOutput {
 public:
  /// Keeps every `h5_every`-th solution in solution.h5 and every `csv_every`-th
  /// of those in solution.csv.
  static Result<std::unique_ptr<RunOutput>> create(const std::string& dir, std::size_t h5_every, std::size_t csv_every);
  void solution(const engine::Solution& s);
  /// A magnetometer report (others are ignored): a row of innovations.csv,
  /// and the innovation carried on the following solutions.
  void update(const engine::AidReport& r);
  /// One truth epoch: the error of `estimate` with the filter's horizontal
  /// 1σ, the CRLB's (NaN: none) and the free-inertial horizontal error (NaN:
  /// none).
  void truth(const TruthSample& t, const ins::NavState& estimate, const Vec2& sigma_ne_m, const Vec2& crlb_sigma_ne_m,
             double ins_err_h_m);
  /// Closes every file and renames it to its name.
  Result<void> finish();
  std::size_t solutions() const { return writer_->rows(); }
  const std::string& dir() const { return dir_; }

 private:
  RunOutput() = default;
  std::string dir_;
  std::unique_ptr<io::SolutionWriter> writer_;
  PartialOfstream errors_, truth_, innovations_;
  std::size_t h5_every_ = 1, seen_ = 0;
  double innovation_ = std::numeric_limits<double>::quiet_NaN(), sqrt_s_ = std::numeric_limits<double>::quiet_NaN();
  Result<void> status_;
};

}  // namespace magvis::session
