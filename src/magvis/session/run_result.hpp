#pragma once
// The figures of one run (RunResult) and of a Monte Carlo over seeds
// (MonteCarloResult): what runFlight, runScenario and monteCarlo return, and
// what summary.json and montecarlo.json hold.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "magvis/engine/engine.hpp"
#include "magvis/eval/run_evaluation.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/session/vision_report.hpp"

namespace magvis::session {

/// One lane's figures over its evaluated epochs.
struct LaneResult {
  std::string name, key;
  eval::RunEvaluation eval;       ///< the final (in-order) solutions against the truth; NIS of the mag updates
  eval::HorizontalErrors live;    ///< the real-time output (onSolution) at the same epochs
  engine::Accounting accounting;  ///< every sample the lane's engine took, by outcome
  std::vector<double> nees;       ///< the NEES of each evaluated epoch
  /// Evaluated epochs whose covariance was not positive definite: the 9×9
  /// position-velocity-tilt block failed its Cholesky factorisation, or a
  /// variance of any state was negative or not finite.
  std::size_t cov_not_pd = 0;
  double crlb_drms_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN: the lane has no CRLB
  std::size_t water_epochs = 0;                                   ///< evaluated epochs over water
  double water_max_err_m = std::numeric_limits<double>::quiet_NaN();
  std::size_t solutions = 0;  ///< final solutions written (0: no output folder)
  double engine_s = 0.0;      ///< computing time inside the lane's engine [s]
};

/// The in-flight Tolles-Lawson fit.
struct TlFitSummary {
  mag::TlFit fit;
  double level_nT = 0.0;  ///< the compensated scalar's offset from the map, removed as the initial mag bias
};

struct RunResult {
  std::string source;      ///< the flight file, or the scenario's name
  bool from_file = false;  ///< source is a flight file
  std::uint64_t seed = 0;
  double duration_s = 0.0;                                   ///< flight time covered
  double wall_s = 0.0;                                       ///< computing time of the whole run
  double loss_s = std::numeric_limits<double>::quiet_NaN();  ///< GNSS lost at (NaN: never)
  double evaluated_from_s = 0.0;
  std::vector<LaneResult> lanes;  ///< lanes[0] is the navigator under test
  std::optional<TlFitSummary> tolles_lawson;
  std::optional<VisionStats> vision;
  std::size_t landmark_tiles = 0;
  std::uint64_t recorded_fixes_not_used = 0;  ///< flight fixes after the loss a vision lane did not take
  double imu_rate_Hz = 0.0;
  std::string map_source, compensation;  ///< where the map and the compensation came from
  std::string main_field;                ///< the main-field model and its folder (MainField::description)
  bool has_truth = true;                 ///< false: nothing was evaluated
  /// false: the run was stopped before the end of its flight (its `stop`);
  /// the figures and files cover what was computed until then.
  bool complete = true;
  std::string interrupted;         ///< why it was stopped, as summary.json says it ("SIGINT"; empty: "stopped")
  std::vector<std::string> notes;  ///< what the run said of its input
  std::vector<std::pair<std::string, std::string>> labels;  ///< extra summary.json strings (mode, convention)
  /// The lane with this key, or null.
  const LaneResult* lane(const std::string& key) const;
};

/// summary.json: "complete" (and "interrupted" when false), the first
/// lane's figures at the top, the others by key.
nlohmann::ordered_json summaryJson(const RunResult& r);
/// The accuracy table and the figures below it, as `magvis demo` and `magvis run` print them.
std::string summaryText(const RunResult& r);

/// A Monte Carlo over seeds: per lane the RMS of the DRMS over the seeds, the
/// CRLB, and the average NEES over the runs at each epoch (ANEES) with its 95 %
/// interval [χ²(d·M, 0.025), χ²(d·M, 0.975)] / M for M runs and d NEES degrees
/// of freedom (Bar-Shalom, Li & Kirubarajan 2001 §5.4.2).
struct MonteCarloLane {
  std::string name, key;
  double drms_m = 0.0, crlb_drms_m = 0.0;
  double anees = 0.0;            ///< mean over the epochs of the ANEES
  double fraction_inside = 0.0;  ///< epochs whose ANEES lies inside the interval
  std::size_t epochs = 0;        ///< common to all runs
  double over_water_max_err_m = 0.0;
  /// Magnetometer NIS over the updates of all runs: those that reached the
  /// filter (the gated ones too), and those the gate let through; NaN without any.
  double nis_mean = 0.0, nis_accepted_mean = 0.0;
  std::vector<double> drms_per_seed_m;
  std::vector<double> nees_mean_per_seed, nees_max_per_seed;  ///< each run's mean and largest epoch NEES
  /// Runs that diverged: one epoch's NEES above MonteCarloResult::nees_divergence
  /// (nees_over_runs), or a covariance that was not positive definite at an
  /// evaluated epoch (cov_not_pd_runs); a run may count in both.
  std::size_t divergences = 0, nees_over_runs = 0, cov_not_pd_runs = 0;
};
struct MonteCarloResult {
  std::vector<RunResult> runs;
  int runs_asked = 0;
  /// false: stopped before the last run ended (runs holds the finished ones,
  /// or the first run's figures so far when it was the one stopped).
  bool complete = true;
  std::string interrupted;  ///< as RunResult::interrupted
  double anees_lo = 0.0, anees_hi = 0.0;
  /// The divergence threshold of one epoch's NEES: 100 × χ²(dof, 0.975).
  double nees_divergence = 0.0;
  std::vector<MonteCarloLane> lanes;
};
/// The statistics of runs of one scenario over seeds (same lanes in each).
MonteCarloResult monteCarloStatistics(std::vector<RunResult> runs);
nlohmann::ordered_json monteCarloJson(const MonteCarloResult& m);
std::string monteCarloText(const MonteCarloResult& m);

}  // namespace magvis::session
