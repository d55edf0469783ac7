#include "run_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/ins/nav_error.hpp"

namespace magvis::app {

ins::NavState truthState(const TruthSample& t) {
  ins::NavState tr;
  tr.t = t.t;
  tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
  tr.v_eb_n = t.v_eb_n;
  tr.q_n_b = t.q_n_b;
  return tr;
}

Result<std::unique_ptr<RunOutput>> RunOutput::create(const std::string& dir, std::size_t h5_every,
                                                     std::size_t csv_every) {
  std::unique_ptr<RunOutput> o(new RunOutput());
  o->dir_ = dir;
  o->h5_every_ = std::max<std::size_t>(1, h5_every);
  auto w = io::SolutionWriter::create(dir + "/solution.h5", dir + "/solution.csv", csv_every);
  if (!w) return w.error();
  o->writer_ = std::move(*w);
  const auto open = [&](std::ofstream& f, const char* name, const char* header) -> Result<void> {
    f.open(dir + "/" + name);
    if (!f) return Error{dir + "/" + name + ": cannot open for writing"};
    f.precision(10);
    f << header << '\n';
    return {};
  };
  if (auto r = open(o->errors_, "errors.csv",
                    "t_s,err_n_m,err_e_m,sigma_n_m,sigma_e_m,crlb_sigma_n_m,crlb_sigma_e_m,ins_err_h_m");
      !r)
    return r.error();
  if (auto r = open(o->truth_, "truth.csv", "t_s,lat_deg,lon_deg,h_m"); !r) return r.error();
  if (auto r = open(o->innovations_, "innovations.csv", "t_s,innovation_nT,sqrt_s_nT,accepted"); !r)
    return r.error();
  return o;
}

void RunOutput::attach(engine::Engine& e, eval::ChiSquareMean* nis) {
  // The final solutions: in time order and as if every sample had come in
  // order, whatever the arrival (the caller flushes the engine at the end).
  e.onFinal([this](const engine::Solution& s) { solution(s); });
  e.onFinalMagUpdate([this, nis](Time t, const filter::UpdateReport& r) {
    magUpdate(t, r);
    if (nis) nis->add(r.nis);
  });
}

Result<mag::MapStack> mapStackFor(const mag::Map& map, double max_alt_m) {
  std::vector<double> levels;
  for (double h = map.grid().alt_m; h < max_alt_m + 200.0; h += 100.0) levels.push_back(h);
  if (levels.size() < 2) levels.push_back(map.grid().alt_m + 100.0);
  return mag::MapStack::build(map, levels);
}

void Progress::at(std::size_t done) {
  if (total_ == 0) return;
  const int pct = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total_));
  if (pct < last_ + 10) return;
  last_ = pct - pct % 10;
  std::fprintf(stderr, "magvis %s: %d %%\n", command_.c_str(), last_);
}

void printAccounting(const engine::Accounting& acc) {
  using engine::Outcome;
  using engine::Sensor;
  for (int k = 0; k < static_cast<int>(Sensor::kCount); ++k) {
    const auto s = static_cast<Sensor>(k);
    if (acc.total(s) == 0) continue;
    std::printf("%-13s fused %llu", engine::toString(s), static_cast<unsigned long long>(acc.count(s, Outcome::kFused)));
    for (int oc = 1; oc < static_cast<int>(Outcome::kCount); ++oc)
      if (acc.count(s, static_cast<Outcome>(oc)))
        std::printf(", %s %llu", engine::toString(static_cast<Outcome>(oc)),
                    static_cast<unsigned long long>(acc.count(s, static_cast<Outcome>(oc))));
    std::printf("\n");
  }
  if (acc.imu_gaps)
    std::printf("%-13s %llu, %.3f s bridged on held rates\n", "imu gaps", static_cast<unsigned long long>(acc.imu_gaps),
                acc.imu_gap_s);
}

void RunOutput::solution(const engine::Solution& s) {
  if (seen_++ % h5_every_ != 0 || !status_) return;
  io::SolutionRow row;
  row.t = s.t;
  row.lat_rad = s.state.lla.lat_rad;
  row.lon_rad = s.state.lla.lon_rad;
  row.h_m = s.state.lla.h_m;
  row.v_eb_n = s.state.v_eb_n;
  row.euler_rad = geo::dcmToEuler(s.state.C_n_b());
  row.sigma = s.sigma.head<9>();
  row.mag_bias_nT = s.mag_bias_nT;
  row.health = s.health;
  row.mag_innovation_nT = innovation_;
  row.mag_sqrt_s_nT = sqrt_s_;
  status_ = writer_->write(row);
}

void RunOutput::magUpdate(Time t, const filter::UpdateReport& r) {
  if (r.dim < 1) return;
  innovation_ = r.innovation[0];
  sqrt_s_ = std::sqrt(r.S(0, 0));
  innovations_ << t.seconds() << ',' << innovation_ << ',' << sqrt_s_ << ',' << (r.accepted ? 1 : 0) << '\n';
}

void RunOutput::truth(const TruthSample& t, const ins::NavState& estimate, const Mat2& P_ne, const Mat2* crlb_ne,
                      double ins_err_h_m) {
  const ins::NavError e = ins::navError(truthState(t), estimate);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // estimate − truth (navError gives truth − estimate)
  errors_ << t.t.seconds() << ',' << -e.dp_n.x() << ',' << -e.dp_n.y() << ',' << std::sqrt(P_ne(0, 0)) << ','
          << std::sqrt(P_ne(1, 1)) << ',' << (crlb_ne ? std::sqrt((*crlb_ne)(0, 0)) : nan) << ','
          << (crlb_ne ? std::sqrt((*crlb_ne)(1, 1)) : nan) << ',' << ins_err_h_m << '\n';
  truth_ << t.t.seconds() << ',' << t.lat_rad * constants::kRadToDeg << ',' << t.lon_rad * constants::kRadToDeg
         << ',' << t.h_m << '\n';
}

Result<void> RunOutput::finish() {
  if (!status_) return status_;
  if (auto r = writer_->finish(); !r) return r;
  for (auto* f : {&errors_, &truth_, &innovations_}) {
    f->flush();
    if (!*f) return Error{dir_ + ": writing the run's CSV files failed"};
  }
  return {};
}

Result<void> writeMapCsv(const std::string& path, const mag::Map& map, int max_per_axis) {
  std::ofstream f(path);
  if (!f) return Error{path + ": cannot open for writing"};
  const mag::MapGrid& g = map.grid();
  const int si = std::max(1, (g.ny + max_per_axis - 1) / max_per_axis);
  const int sj = std::max(1, (g.nx + max_per_axis - 1) / max_per_axis);
  f.precision(10);
  f << "lat_deg,lon_deg,anomaly_nT\n";
  for (int i = 0; i < g.ny; i += si) {
    for (int j = 0; j < g.nx; j += sj) {
      const std::size_t k = static_cast<std::size_t>(i) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(j);
      const bool valid = g.mask.empty() || g.mask[k];
      f << (g.lat0_rad + i * g.dlat_rad) * constants::kRadToDeg << ','
        << (g.lon0_rad + j * g.dlon_rad) * constants::kRadToDeg << ',';
      if (valid && std::isfinite(map.value(i, j)))
        f << map.value(i, j) << '\n';
      else
        f << "nan\n";
    }
    f << '\n';
  }
  f.flush();
  if (!f) return Error{path + ": write failed"};
  return {};
}

void RunEvaluation::add(const TruthSample& t, const engine::Navigator& nav) {
  add(t, nav.state(), nav.P().topLeftCorner<9, 9>());
}

void RunEvaluation::add(const TruthSample& t, const ins::NavState& estimate, const Mat<9, 9>& P) {
  const ins::NavError e = ins::navError(truthState(t), estimate);
  errors.add(e.dp_n.x(), e.dp_n.y());
  if (nees.dof() == 2) {
    const Vec2 x = e.dp_n.head<2>();
    nees.add(x.dot(P.topLeftCorner<2, 2>().ldlt().solve(x)));
    return;
  }
  Vec<9> x;
  x << e.dp_n, e.dv_n, e.psi;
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
  j << ", \"imu_gaps\": {\"count\": " << a.imu_gaps << ", \"seconds\": " << jsonNumber(a.imu_gap_s) << "}"
    << ", \"delayed\": {\"replays\": " << a.replays << ", \"replayed\": " << a.replayed
    << ", \"history_overflows\": " << a.history_overflows << "}}";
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
    << indent << "\"nees_dof\": " << e.nees.dof() << ",\n"
    << indent << "\"nees_bounds\": [" << jsonNumber(nb.first) << ", " << jsonNumber(nb.second) << "],\n"
    << indent << "\"nis_mean\": " << (e.nis.count() ? jsonNumber(e.nis.mean()) : "null") << ",\n"
    << indent << "\"nis_bounds\": [" << jsonNumber(ib.first) << ", " << jsonNumber(ib.second) << "],\n"
    << indent << "\"samples\": " << accountingJson(a);
  return j.str();
}

}  // namespace magvis::app
