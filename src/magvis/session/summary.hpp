#pragma once
// Numbers and objects of the run summaries (summary.json, montecarlo.json,
// the printed tables), written with nlohmann-json so that any string (a path
// with a quote or a backslash) is escaped and any number is valid JSON.
#include <cstdarg>
#include <string>

#include <nlohmann/json.hpp>

#include "magvis/core/format.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/eval/run_evaluation.hpp"

namespace magvis::session {

/// A finite value rounded to 6 significant digits; null when not finite.
nlohmann::ordered_json jsonNumber(double v);
/// A CSV cell: 6 significant digits, `nan` when not finite.
std::string csvNumber(double v);
using magvis::format;  ///< printf into a std::string (core/format.hpp)

/// {"imu": {"fused": n, "rejected": {reason: n, …}}, …, "imu_gaps": …, "delayed": …}
nlohmann::ordered_json accountingJson(const engine::Accounting& a);
/// The accuracy members of summary.json (drms_m … nis_bounds).
nlohmann::ordered_json evaluationJson(const eval::RunEvaluation& e);
/// The fused and rejected counts per sensor, a line each.
std::string accountingText(const engine::Accounting& a);
/// "8000 rejected: non_finite 8000" — a sensor's rejections by reason.
std::string rejectedText(const engine::Accounting& a, engine::Sensor s);

}  // namespace magvis::session
