#pragma once
// Evaluation of an engine run against the truth, and its JSON, shared by
// `magvis demo` and `magvis run`.
#include <cstddef>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/eval/metrics.hpp"
#include "magvis/io/solution_writer.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::app {

/// The navigation state of a truth sample.
ins::NavState truthState(const TruthSample& t);

struct RunEvaluation {
  /// NEES over 9 states (position, velocity, tilt) or 2 (horizontal position,
  /// when the truth has no velocity and attitude).
  explicit RunEvaluation(int nees_dof = 9) : nees(nees_dof) {}
  eval::HorizontalErrors errors;
  eval::ChiSquareMean nees;
  eval::ChiSquareMean nis{1};   ///< magnetometer updates
  /// Adds the error of `nav` against `truth` (horizontal, and the 9-state NEES).
  void add(const TruthSample& truth, const engine::Navigator& nav);
  /// The same for an estimate with its covariance of δp, δv, ψ.
  void add(const TruthSample& truth, const ins::NavState& estimate, const Mat<9, 9>& P);
};

/// The files of a run's output folder, as `magvis report` reads them
/// (docs/file-formats.md): solution.h5 and solution.csv, errors.csv and
/// truth.csv (with the truth), innovations.csv.
class RunOutput {
 public:
  /// Keeps every `h5_every`-th solution in solution.h5 and every `csv_every`-th
  /// of those in solution.csv.
  static Result<std::unique_ptr<RunOutput>> create(const std::string& dir, std::size_t h5_every,
                                                   std::size_t csv_every);
  /// Writes the engine's solutions and magnetometer updates from now on (and
  /// adds each update's NIS to `nis` when given).
  void attach(engine::Engine& e, eval::ChiSquareMean* nis = nullptr);
  void solution(const engine::Solution& s);
  void magUpdate(Time t, const filter::UpdateReport& r);
  /// One truth epoch: the error of `estimate` with the filter's horizontal
  /// covariance `P_ne`, the CRLB's (nullptr: none) and the free-inertial
  /// horizontal error (NaN: none).
  void truth(const TruthSample& t, const ins::NavState& estimate, const Mat2& P_ne, const Mat2* crlb_ne,
             double ins_err_h_m);
  Result<void> finish();
  std::size_t solutions() const { return writer_->rows(); }
  const std::string& dir() const { return dir_; }

 private:
  RunOutput() = default;
  std::string dir_;
  std::unique_ptr<io::SolutionWriter> writer_;
  std::ofstream errors_, truth_, innovations_;
  std::size_t h5_every_ = 1, seen_ = 0;
  double innovation_ = std::numeric_limits<double>::quiet_NaN(), sqrt_s_ = std::numeric_limits<double>::quiet_NaN();
  Result<void> status_;
};

/// The map as `lat_deg,lon_deg,anomaly_nT` rows, one latitude row after the
/// other with an empty line between them (gnuplot's grid layout), decimated to
/// at most `max_per_axis` nodes per axis; masked cells are `nan`.
Result<void> writeMapCsv(const std::string& path, const mag::Map& map, int max_per_axis = 300);

/// The map stack a run navigates on: 100 m levels from the map's altitude to
/// 200 m above `max_alt_m`.
Result<mag::MapStack> mapStackFor(const mag::Map& map, double max_alt_m);

/// A progress line on stderr every 10 % ("magvis run: 40 %").
class Progress {
 public:
  Progress(std::string command, std::size_t total) : command_(std::move(command)), total_(total) {}
  void at(std::size_t done);

 private:
  std::string command_;
  std::size_t total_;
  int last_ = -10;
};

/// Prints the fused/rejected counts per sensor (the lines of `magvis run`).
void printAccounting(const engine::Accounting& a);

/// "null" for non-finite values, else 6 significant digits.
std::string jsonNumber(double v);
/// {"imu": {"fused": n, "rejected": {reason: n, …}}, …}
std::string accountingJson(const engine::Accounting& a);
/// The accuracy keys of summary.json (drms_m … samples), one per line with `indent`.
std::string evaluationJson(const RunEvaluation& e, const engine::Accounting& a, const char* indent);

}  // namespace magvis::app
