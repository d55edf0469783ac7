#include "run_eval.hpp"

#include <cmath>
#include <sstream>

#include "magvis/ins/nav_error.hpp"

namespace magvis::app {

void RunEvaluation::add(const TruthSample& t, const engine::Navigator& nav) {
  ins::NavState tr;
  tr.t = t.t;
  tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
  tr.v_eb_n = t.v_eb_n;
  tr.q_n_b = t.q_n_b;
  const ins::NavError e = ins::navError(tr, nav.state());
  errors.add(e.dp_n.x(), e.dp_n.y());
  Vec<9> x;
  x << e.dp_n, e.dv_n, e.psi;
  const Mat<9, 9> P = nav.P().topLeftCorner<9, 9>();
  nees.add(x.dot(P.ldlt().solve(x)));
}

std::string jsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string accountingJson(const engine::Accounting& a) {
  std::ostringstream j;
  j << "{";
  for (int k = 0; k < static_cast<int>(engine::Sensor::kCount); ++k) {
    const auto sensor = static_cast<engine::Sensor>(k);
    j << (k ? ", " : "") << "\"" << engine::toString(sensor) << "\": {\"fused\": "
      << a.count(sensor, engine::Outcome::kFused) << ", \"rejected\": {";
    for (int o = 1; o < static_cast<int>(engine::Outcome::kCount); ++o) {
      const auto outcome = static_cast<engine::Outcome>(o);
      j << (o > 1 ? ", " : "") << "\"" << engine::toString(outcome) << "\": " << a.count(sensor, outcome);
    }
    j << "}}";
  }
  j << "}";
  return j.str();
}

std::string evaluationJson(const RunEvaluation& e, const engine::Accounting& a, const char* indent) {
  std::ostringstream j;
  const auto nb = e.nees.bounds95();
  const auto ib = e.nis.bounds95();
  j << indent << "\"drms_m\": " << jsonNumber(e.errors.drms()) << ",\n"
    << indent << "\"cep50_m\": " << jsonNumber(e.errors.cep(50.0)) << ",\n"
    << indent << "\"cep95_m\": " << jsonNumber(e.errors.cep(95.0)) << ",\n"
    << indent << "\"max_err_m\": " << jsonNumber(e.errors.max()) << ",\n"
    << indent << "\"final_err_m\": " << jsonNumber(e.errors.final()) << ",\n"
    << indent << "\"nees_mean\": " << jsonNumber(e.nees.mean()) << ",\n"
    << indent << "\"nees_dof\": 9,\n"
    << indent << "\"nees_bounds\": [" << jsonNumber(nb.first) << ", " << jsonNumber(nb.second) << "],\n"
    << indent << "\"nis_mean\": " << (e.nis.count() ? jsonNumber(e.nis.mean()) : "null") << ",\n"
    << indent << "\"nis_bounds\": [" << jsonNumber(ib.first) << ", " << jsonNumber(ib.second) << "],\n"
    << indent << "\"samples\": " << accountingJson(a);
  return j.str();
}

}  // namespace magvis::app
