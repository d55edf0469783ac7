#include "magvis/session/run_result.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "magvis/core/chi_square.hpp"
#include "magvis/eval/metrics.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

using json = nlohmann::ordered_json;

const LaneResult* RunResult::lane(const std::string& key) const {
  for (const LaneResult& l : lanes)
    if (l.key == key) return &l;
  return nullptr;
}

namespace {

json laneJson(const LaneResult& l) {
  json j = evaluationJson(l.eval);
  j["samples"] = accountingJson(l.accounting);
  j["crlb_drms_m"] = jsonNumber(l.crlb_drms_m);
  j["live_drms_m"] = jsonNumber(l.live.drms());
  j["over_water"] = {{"epochs", l.water_epochs}, {"max_err_m", jsonNumber(l.water_max_err_m)}};
  return j;
}

json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(jsonNumber(x));
  return a;
}

// p5, p50, p95 and the largest of a per-seed figure.
json percentiles(const std::vector<double>& v) {
  return {{"p5", jsonNumber(eval::percentile(v, 5.0))},
          {"p50", jsonNumber(eval::percentile(v, 50.0))},
          {"p95", jsonNumber(eval::percentile(v, 95.0))},
          {"max", jsonNumber(eval::percentile(v, 100.0))}};
}

}  // namespace

json summaryJson(const RunResult& r) {
  json j;
  j["complete"] = r.complete;
  if (!r.complete) j["interrupted"] = r.interrupted.empty() ? std::string("stopped") : r.interrupted;
  j[r.from_file ? "flight" : "scenario"] = r.source;
  if (!r.from_file) j["seed"] = r.seed;
  for (const auto& [k, v] : r.labels) j[k] = v;
  const LaneResult& top = r.lanes.front();
  j["aiding"] = top.name;
  const json top_json = laneJson(top);
  for (const auto& [k, v] : top_json.items()) j[k] = v;
  const LaneResult* ins = r.lane("ins_only");
  j["ins_drms_m"] = jsonNumber(ins && r.has_truth ? ins->eval.errors.drms() : std::nan(""));
  j["duration_s"] = jsonNumber(r.duration_s);
  j["evaluated_from_s"] = jsonNumber(r.evaluated_from_s);
  j["gnss_lost_s"] = jsonNumber(r.loss_s);
  j["wall_s"] = jsonNumber(r.wall_s);
  j["realtime_factor"] = jsonNumber(r.duration_s / r.wall_s);
  j["map"] = r.map_source;
  j["main_field"] = r.main_field;
  j["compensation"] = r.compensation;
  if (r.tolles_lawson)
    j["tolles_lawson"] = {{"improvement_ratio", jsonNumber(r.tolles_lawson->fit.improvement_ratio)},
                          {"std_after_nT", jsonNumber(r.tolles_lawson->fit.std_after_nT)},
                          {"level_nT", jsonNumber(r.tolles_lawson->level_nT)}};
  for (std::size_t k = 1; k < r.lanes.size(); ++k) j[r.lanes[k].key] = laneJson(r.lanes[k]);
  if (r.vision) {
    json v = r.vision->json();
    v["landmark_tiles"] = r.landmark_tiles;
    v["recorded_fixes_not_used"] = r.recorded_fixes_not_used;
    j["vision"] = v;
  }
  return j;
}

std::string summaryText(const RunResult& r) {
  std::string out = format("%-12s %9s %9s %9s %9s %9s %9s %10s %14s %9s\n", "aiding", "DRMS m", "CEP50 m", "CEP95 m",
                           "max m", "final m", "CRLB m", "NEES(9)", "NIS all/acc.", "live m");
  const auto opt = [](double v) { return std::isfinite(v) ? format("%.1f", v) : std::string("-"); };
  for (const LaneResult& l : r.lanes)
    out += format(
        "%-12s %9.1f %9.1f %9.1f %9.1f %9.1f %9s %10.2f %14s %9.1f\n", l.name.c_str(), l.eval.errors.drms(),
        l.eval.errors.cep(50), l.eval.errors.cep(95), l.eval.errors.max(), l.eval.errors.final(),
        opt(l.crlb_drms_m).c_str(), l.eval.nees.mean(),
        l.eval.nis.count() ? format("%.2f / %.2f", l.eval.nis.mean(), l.eval.nis_accepted.mean()).c_str() : "-",
        l.live.drms());
  return out;
}

MonteCarloResult monteCarloStatistics(std::vector<RunResult> runs) {
  MonteCarloResult m;
  m.runs = std::move(runs);
  if (m.runs.empty()) return m;
  const auto M = static_cast<double>(m.runs.size());
  const double dof = m.runs.front().lanes.front().eval.nees.dof();
  m.nees_divergence = 100.0 * chiSquareQuantile(dof, 0.975);
  for (std::size_t k = 0; k < m.runs.front().lanes.size(); ++k) {
    MonteCarloLane ml;
    ml.name = m.runs.front().lanes[k].name;
    ml.key = m.runs.front().lanes[k].key;
    double drms2 = 0.0, crlb2 = 0.0, nis = 0.0, nis_acc = 0.0;
    std::size_t n_nis = 0, n_nis_acc = 0;
    std::vector<const std::vector<double>*> nees;
    for (const RunResult& r : m.runs) {
      const LaneResult& l = r.lanes[k];
      if (l.water_epochs) ml.over_water_max_err_m = std::max(ml.over_water_max_err_m, l.water_max_err_m);
      drms2 += l.eval.errors.drms() * l.eval.errors.drms();
      crlb2 += l.crlb_drms_m * l.crlb_drms_m;
      ml.drms_per_seed_m.push_back(l.eval.errors.drms());
      nis += l.eval.nis.mean() * static_cast<double>(l.eval.nis.count());
      n_nis += l.eval.nis.count();
      nis_acc += l.eval.nis_accepted.mean() * static_cast<double>(l.eval.nis_accepted.count());
      n_nis_acc += l.eval.nis_accepted.count();
      nees.push_back(&l.nees);
      const double nees_max = l.nees.empty() ? 0.0 : *std::max_element(l.nees.begin(), l.nees.end());
      ml.nees_mean_per_seed.push_back(l.eval.nees.mean());
      ml.nees_max_per_seed.push_back(nees_max);
      // NaN compares false: a NaN NEES is a divergence too.
      const bool over = !(nees_max <= m.nees_divergence);
      ml.nees_over_runs += over;
      ml.cov_not_pd_runs += l.cov_not_pd > 0;
      ml.divergences += over || l.cov_not_pd > 0;
    }
    ml.drms_m = std::sqrt(drms2 / M);
    ml.crlb_drms_m = std::sqrt(crlb2 / M);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    ml.nis_mean = n_nis ? nis / static_cast<double>(n_nis) : nan;
    ml.nis_accepted_mean = n_nis_acc ? nis_acc / static_cast<double>(n_nis_acc) : nan;
    const eval::AneesStatistics a = eval::aneesStatistics(nees, dof);
    m.anees_lo = a.lo;
    m.anees_hi = a.hi;
    ml.epochs = a.epochs;
    ml.anees = a.mean;
    ml.fraction_inside = a.fraction_inside;
    m.lanes.push_back(std::move(ml));
  }
  return m;
}

json monteCarloJson(const MonteCarloResult& m) {
  json j;
  j["complete"] = m.complete;
  if (!m.complete) j["interrupted"] = m.interrupted.empty() ? std::string("stopped") : m.interrupted;
  j["runs"] = m.runs.size();
  j["runs_asked"] = m.runs_asked;
  json seeds = json::array();
  for (const RunResult& r : m.runs) seeds.push_back(r.seed);
  j["seeds"] = seeds;
  j["anees_bounds"] = {jsonNumber(m.anees_lo), jsonNumber(m.anees_hi)};
  for (const MonteCarloLane& l : m.lanes) {
    json d = json::array();
    for (double v : l.drms_per_seed_m) d.push_back(jsonNumber(v));
    j[l.key] = {{"drms_m", jsonNumber(l.drms_m)},
                {"crlb_drms_m", jsonNumber(l.crlb_drms_m)},
                {"anees_mean", jsonNumber(l.anees)},
                {"anees_fraction_inside", jsonNumber(l.fraction_inside)},
                {"epochs", l.epochs},
                {"over_water_max_err_m", jsonNumber(l.over_water_max_err_m)},
                {"nis_mean", jsonNumber(l.nis_mean)},
                {"nis_accepted_mean", jsonNumber(l.nis_accepted_mean)},
                {"drms_per_seed_m", d},
                {"nees_mean_per_seed", numbers(l.nees_mean_per_seed)},
                {"nees_max_per_seed", numbers(l.nees_max_per_seed)},
                {"drms_percentiles_m", percentiles(l.drms_per_seed_m)},
                {"nees_mean_percentiles", percentiles(l.nees_mean_per_seed)},
                {"nees_max_percentiles", percentiles(l.nees_max_per_seed)},
                {"divergences", l.divergences},
                {"runs_nees_over_threshold", l.nees_over_runs},
                {"runs_covariance_not_positive_definite", l.cov_not_pd_runs}};
  }
  j["nees_divergence_threshold"] = jsonNumber(m.nees_divergence);
  return j;
}

std::string monteCarloText(const MonteCarloResult& m) {
  std::string out = format("Monte Carlo over %zu seeds (after the GNSS loss):\n", m.runs.size());
  out += format("%-12s %10s %10s %11s %10s %16s %20s\n", "aiding", "DRMS m", "CRLB m", "DRMS/CRLB", "ANEES",
                "epochs in 95 %", "mag NIS all / acc.");
  for (const MonteCarloLane& l : m.lanes) {
    const bool crlb = std::isfinite(l.crlb_drms_m);
    const auto opt = [](double v) { return std::isfinite(v) ? format("%.2f", v) : std::string("-"); };
    out += format("%-12s %10.1f %10s %11s %10.2f %15.1f%% %20s\n", l.name.c_str(), l.drms_m,
                  crlb ? format("%.4g", l.crlb_drms_m).c_str() : "-",
                  crlb ? format("%.4g", l.drms_m / l.crlb_drms_m).c_str() : "-", l.anees, 100.0 * l.fraction_inside,
                  (opt(l.nis_mean) + " / " + opt(l.nis_accepted_mean)).c_str());
  }
  out += format("ANEES 95 %% interval for %zu runs: %.2f .. %.2f\n", m.runs.size(), m.anees_lo, m.anees_hi);
  out += format("\n%-12s %27s %27s %27s %12s\n", "per run", "DRMS m p50 / p95 / max", "mean NEES p50 / p95 / max",
                "max NEES p50 / p95 / max", "divergences");
  for (const MonteCarloLane& l : m.lanes) {
    const auto three = [](const std::vector<double>& v) {
      return format("%.3g / %.3g / %.3g", eval::percentile(v, 50.0), eval::percentile(v, 95.0),
                    eval::percentile(v, 100.0));
    };
    out += format("%-12s %27s %27s %27s %12zu\n", l.name.c_str(), three(l.drms_per_seed_m).c_str(),
                  three(l.nees_mean_per_seed).c_str(), three(l.nees_max_per_seed).c_str(), l.divergences);
  }
  out += format(
      "divergence: an epoch's NEES above %.4g (100 x chi-square 97.5 %%), or a covariance not positive definite\n",
      m.nees_divergence);
  return out;
}

}  // namespace magvis::session
