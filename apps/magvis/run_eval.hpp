#pragma once
// Evaluation of an engine run against the truth, and its JSON, shared by
// `magvis demo` and `magvis run`.
#include <string>

#include "magvis/engine/engine.hpp"
#include "magvis/eval/metrics.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::app {

struct RunEvaluation {
  eval::HorizontalErrors errors;
  eval::ChiSquareMean nees{9};  ///< position, velocity, tilt
  eval::ChiSquareMean nis{1};   ///< magnetometer updates
  /// Adds the error of `nav` against `truth` (horizontal, and the 9-state NEES).
  void add(const TruthSample& truth, const engine::Navigator& nav);
};

/// "null" for non-finite values, else 6 significant digits.
std::string jsonNumber(double v);
/// {"imu": {"fused": n, "rejected": {reason: n, …}}, …}
std::string accountingJson(const engine::Accounting& a);
/// The accuracy keys of summary.json (drms_m … samples), one per line with `indent`.
std::string evaluationJson(const RunEvaluation& e, const engine::Accounting& a, const char* indent);

}  // namespace magvis::app
