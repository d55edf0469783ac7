#include "magvis/session/run_output.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "magvis/core/constants.hpp"
#include "magvis/eval/run_evaluation.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/ins/nav_error.hpp"

namespace magvis::session {

const std::vector<std::string>& runOutputNames() {
  static const std::vector<std::string> names{"summary.json",    "solution.h5",     "solution.csv", "errors.csv",
                                              "truth.csv",       "innovations.csv", "map.csv",      "vision.csv",
                                              "montecarlo.json", "track.png",       "error_ne.png", "innovations.png",
                                              "track.kml",       "report.gp"};
  return names;
}

Result<void> clearRunOutputs(const std::string& dir) {
  for (const std::string& n : runOutputNames())
    for (const std::string& p : {dir + "/" + n, dir + "/" + n + PartialFile::kSuffix}) {
      std::error_code ec;
      std::filesystem::remove(p, ec);
      if (ec) return Error{p + ": an earlier run's file cannot be removed: " + ec.message()};
    }
  return {};
}

Result<std::unique_ptr<RunOutput>> RunOutput::create(const std::string& dir, std::size_t h5_every,
                                                     std::size_t csv_every) {
  std::unique_ptr<RunOutput> o(new RunOutput());
  o->dir_ = dir;
  o->h5_every_ = std::max<std::size_t>(1, h5_every);
  auto w = io::SolutionWriter::create(dir + "/solution.h5", dir + "/solution.csv", csv_every);
  if (!w) return w.error();
  o->writer_ = std::move(*w);
  const auto open = [&](PartialOfstream& f, const char* name, const char* header) -> Result<void> {
    if (auto r = f.open(dir + "/" + name); !r) return r;
    f.stream().precision(10);
    f << header << '\n';
    return {};
  };
  if (auto r = open(o->errors_, "errors.csv",
                    "t_s,err_n_m,err_e_m,sigma_n_m,sigma_e_m,crlb_sigma_n_m,crlb_sigma_e_m,ins_err_h_m");
      !r)
    return r.error();
  if (auto r = open(o->truth_, "truth.csv", "t_s,lat_deg,lon_deg,h_m"); !r) return r.error();
  if (auto r = open(o->innovations_, "innovations.csv", "t_s,innovation_nT,sqrt_s_nT,accepted"); !r) return r.error();
  return o;
}

void RunOutput::solution(const engine::Solution& s) {
  if (seen_++ % h5_every_ != 0 || !status_) return;
  status_ = writer_->write(s, innovation_, sqrt_s_);
}

void RunOutput::update(const engine::AidReport& a) {
  if (a.sensor != engine::Sensor::kScalarMag || !a.reachedFilter()) return;
  const filter::UpdateReport& r = a.update;
  innovation_ = r.innovation[0];
  sqrt_s_ = std::sqrt(r.S(0, 0));
  innovations_ << a.t.seconds() << ',' << innovation_ << ',' << sqrt_s_ << ',' << (r.accepted ? 1 : 0) << '\n';
}

void RunOutput::truth(const TruthSample& t, const ins::NavState& estimate, const Vec2& sigma_ne_m,
                      const Vec2& crlb_sigma_ne_m, double ins_err_h_m) {
  const ins::NavError e = ins::navError(eval::truthState(t), estimate);
  // estimate − truth (navError gives truth − estimate)
  errors_ << t.t.seconds() << ',' << -e.dp_n.x() << ',' << -e.dp_n.y() << ',' << sigma_ne_m.x() << ',' << sigma_ne_m.y()
          << ',' << crlb_sigma_ne_m.x() << ',' << crlb_sigma_ne_m.y() << ',' << ins_err_h_m << '\n';
  truth_ << t.t.seconds() << ',' << t.lat_rad * constants::kRadToDeg << ',' << t.lon_rad * constants::kRadToDeg << ','
         << t.h_m << '\n';
}

Result<void> RunOutput::finish() {
  if (!status_) return status_;
  if (auto r = writer_->finish(); !r) return r;
  for (auto* f : {&errors_, &truth_, &innovations_})
    if (auto r = f->commit(); !r) return r;
  return {};
}

}  // namespace magvis::session
