#include "magvis/session/summary.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

namespace magvis::session {

nlohmann::ordered_json jsonNumber(double v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

std::string csvNumber(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

nlohmann::ordered_json accountingJson(const engine::Accounting& a) {
  using engine::Outcome;
  using engine::Sensor;
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (int k = 0; k < static_cast<int>(Sensor::kCount); ++k) {
    const auto sensor = static_cast<Sensor>(k);
    nlohmann::ordered_json rejected = nlohmann::ordered_json::object();
    for (int o = 1; o < static_cast<int>(Outcome::kCount); ++o)
      rejected[engine::toString(static_cast<Outcome>(o))] = a.count(sensor, static_cast<Outcome>(o));
    j[engine::toString(sensor)] = {{"fused", a.count(sensor, Outcome::kFused)}, {"rejected", rejected}};
  }
  j["imu_gaps"] = {{"count", a.imu_gaps}, {"seconds", jsonNumber(a.imu_gap_s)}};
  j["imu_clock_jumps"] = a.imu_clock_jumps;
  j["fix_reacquisitions"] = a.fix_reacquisitions;
  j["mag_bias_steps"] = a.mag_bias_steps;
  j["delayed"] = {{"replays", a.replays}, {"replayed", a.replayed}, {"history_overflows", a.history_overflows}};
  return j;
}

nlohmann::ordered_json evaluationJson(const eval::RunEvaluation& e) {
  const auto nb = e.nees.bounds95();
  const auto ib = e.nis.bounds95();
  return {{"drms_m", jsonNumber(e.errors.drms())},
          {"cep50_m", jsonNumber(e.errors.cep(50.0))},
          {"cep95_m", jsonNumber(e.errors.cep(95.0))},
          {"max_err_m", jsonNumber(e.errors.max())},
          {"final_err_m", jsonNumber(e.errors.final())},
          {"nees_mean", jsonNumber(e.nees.mean())},
          {"nees_dof", e.nees.dof()},
          {"nees_bounds", {jsonNumber(nb.first), jsonNumber(nb.second)}},
          {"nis_mean", e.nis.count() ? jsonNumber(e.nis.mean()) : nlohmann::ordered_json(nullptr)},
          {"nis_bounds", {jsonNumber(ib.first), jsonNumber(ib.second)}},
          {"nis_accepted_mean",
           e.nis_accepted.count() ? jsonNumber(e.nis_accepted.mean()) : nlohmann::ordered_json(nullptr)},
          {"nis_gated", e.nis.count() - e.nis_accepted.count()}};
}

std::string accountingText(const engine::Accounting& acc) {
  using engine::Outcome;
  using engine::Sensor;
  std::string out;
  for (int k = 0; k < static_cast<int>(Sensor::kCount); ++k) {
    const auto s = static_cast<Sensor>(k);
    if (acc.total(s) == 0) continue;
    out += format("%-13s fused %llu", engine::toString(s),
                  static_cast<unsigned long long>(acc.count(s, Outcome::kFused)));
    for (int oc = 1; oc < static_cast<int>(Outcome::kCount); ++oc)
      if (acc.count(s, static_cast<Outcome>(oc)))
        out += format(", %s %llu", engine::toString(static_cast<Outcome>(oc)),
                      static_cast<unsigned long long>(acc.count(s, static_cast<Outcome>(oc))));
    out += "\n";
  }
  if (acc.imu_gaps)
    out += format("%-13s %llu, %.3f s bridged on held rates\n", "imu gaps",
                  static_cast<unsigned long long>(acc.imu_gaps), acc.imu_gap_s);
  if (acc.imu_clock_jumps)
    out += format("%-13s %llu: the IMU came back beyond the lead bound, confirmed by the samples after\n",
                  "clock jumps", static_cast<unsigned long long>(acc.imu_clock_jumps));
  if (acc.fix_reacquisitions)
    out += format("%-13s %llu: position fixes fused after consecutive gated ones agreed with each other\n",
                  "reacquired", static_cast<unsigned long long>(acc.fix_reacquisitions));
  if (acc.mag_bias_steps)
    out += format("%-13s %llu: magnetometer readings fused as a step of the bias after consecutive gated ones agreed\n",
                  "bias steps", static_cast<unsigned long long>(acc.mag_bias_steps));
  return out;
}

std::string rejectedText(const engine::Accounting& acc, engine::Sensor s) {
  using engine::Outcome;
  std::string reasons;
  std::uint64_t n = 0;
  for (int oc = 1; oc < static_cast<int>(Outcome::kCount); ++oc) {
    const std::uint64_t k = acc.count(s, static_cast<Outcome>(oc));
    if (k == 0) continue;
    n += k;
    reasons += format("%s%s %llu", reasons.empty() ? "" : ", ", engine::toString(static_cast<Outcome>(oc)),
                      static_cast<unsigned long long>(k));
  }
  return format("%llu rejected%s%s", static_cast<unsigned long long>(n), reasons.empty() ? "" : ": ", reasons.c_str());
}

}  // namespace magvis::session
