#include "magvis/session/vision_report.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "magvis/core/constants.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

namespace {
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v.back();
}
}  // namespace

Result<void> VisionLog::open(const std::string& path) {
  if (auto r = out_.open(path); !r) return r;
  out_ << "t_s,outcome,accepted,lat_deg,lon_deg,agl_m,land_fraction,cloud_fraction,features,window_landmarks,matches,"
          "inliers,rms_px,tilt_deg,err_n_m,err_e_m,err_d_m,sigma_n_m,sigma_e_m,sigma_d_m,processing_ms,method,"
          "pnp,correlation,corr_peak,corr_psr,corr_second,corr_structure\n";
  out_.stream().precision(10);
  return {};
}

Result<void> VisionLog::finish() {
  if (!out_.isOpen()) return {};
  return out_.commit();
}

void VisionLog::add(Time t, const vision::FixResult& r, const FrameScene& scene, const geo::Lla* truth,
                    const geo::Lla& prior) {
  if (!out_.isOpen()) return;
  const double nan = std::nan("");
  Vec3 e(nan, nan, nan), sd(nan, nan, nan);
  if (r.accepted()) {
    if (truth) e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, *truth);
    sd = r.fix.cov_ned_m2.diagonal().cwiseSqrt();
    if (!r.fix.has_height) e.z() = sd.z() = nan;  // a horizontal fix says nothing of the height
  }
  const auto n = [](double v) { return csvNumber(v); };
  const bool declined = r.outcome == vision::FixOutcome::kAltitudeRange ||
                        r.outcome == vision::FixOutcome::kPriorTooWide;
  out_ << t.seconds() << ',' << vision::toString(r.outcome) << ','
       << (r.accepted() ? 1
           : declined   ? -1
                        : 0)
       << ',' << n(prior.lat_rad * constants::kRadToDeg) << ',' << n(prior.lon_rad * constants::kRadToDeg) << ','
       << (scene.known ? n(scene.agl_m) : "nan") << ',' << (scene.known ? n(scene.land_fraction) : "nan") << ','
       << (scene.known ? n(scene.cloud_fraction) : "nan") << ',' << r.features << ',' << r.window_landmarks << ','
       << r.matches << ',' << r.inliers << ',' << n(r.rms_px) << ',' << n(r.tilt_deg) << ',' << n(e.x()) << ','
       << n(e.y()) << ',' << n(e.z()) << ',' << n(sd.x()) << ',' << n(sd.y()) << ',' << n(sd.z()) << ','
       << n(r.processing_s * 1e3) << ',' << vision::toString(r.method) << ',' << vision::toString(r.pnp_outcome) << ','
       << vision::toString(r.corr_outcome) << ',' << n(r.corr_peak) << ',' << n(r.corr_psr) << ',' << n(r.corr_second)
       << ',' << n(r.corr_structure) << '\n';
}

void VisionStats::add(const vision::FixResult& r, const FrameScene& scene, const geo::Lla* truth) {
  ++frames_;
  ++outcomes_[static_cast<std::size_t>(r.outcome)];
  // Frames declined before any image work (out of the height band, prior too
  // wide) say nothing about the pipeline's speed.
  if (r.outcome != vision::FixOutcome::kAltitudeRange && r.outcome != vision::FixOutcome::kPriorTooWide)
    processing_s_.push_back(r.processing_s);
  if (scene.render_s >= 0.0) render_s_.push_back(scene.render_s);
  const bool in_band = scene.known && scene.agl_m >= band_lo_m && scene.agl_m <= band_hi_m;
  if (in_band && scene.land_fraction >= land_min) {
    ++land_frames_;
    if (r.accepted()) ++land_accepted_;
  }
  if (scene.known && scene.land_fraction < featureless_max) {
    ++featureless_frames_;
    if (r.accepted()) ++featureless_accepted_;
  }
  ++pnp_outcomes_[static_cast<std::size_t>(r.pnp_outcome)];
  ++corr_outcomes_[static_cast<std::size_t>(r.corr_outcome)];
  if (r.accepted()) ++methods_[static_cast<std::size_t>(r.method)];
  if (!r.accepted() || !truth) return;
  const Vec3 d = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, *truth);
  const Vec2 dh = d.head<2>();
  const double h = dh.norm(), nees2 = dh.dot(r.fix.cov_ned_m2.topLeftCorner<2, 2>().ldlt().solve(dh));
  const bool wrong = h > wrong_m || nees2 > wrong_sigma * wrong_sigma;
  if (!in_band) {
    // Outside the band (above 1000 m, up to the camera's ceiling): counted
    // apart, so a wrong fix there is not hidden by the band's figures.
    ++out_fixes_;
    out_max_h_ = std::max(out_max_h_, h);
    if (wrong) ++out_wrong_;
    return;
  }
  sum_n2_ += d.x() * d.x();
  sum_e2_ += d.y() * d.y();
  max_h_ = std::max(max_h_, h);
  sum_nees2_ += nees2;
  if (r.fix.has_height) {
    sum_nees_ += d.dot(r.fix.cov_ned_m2.ldlt().solve(d));
    ++n_err3_;
  }
  if (wrong) ++wrong_;
  ++n_err_;
}

double VisionStats::sigmaH() const {
  return n_err_ ? std::sqrt((sum_n2_ + sum_e2_) / (2.0 * static_cast<double>(n_err_))) : std::nan("");
}
double VisionStats::drms() const {
  return n_err_ ? std::sqrt((sum_n2_ + sum_e2_) / static_cast<double>(n_err_)) : std::nan("");
}
double VisionStats::meanNees() const { return n_err3_ ? sum_nees_ / static_cast<double>(n_err3_) : std::nan(""); }
double VisionStats::meanNees2() const { return n_err_ ? sum_nees2_ / static_cast<double>(n_err_) : std::nan(""); }
double VisionStats::processingPercentile(double p) const { return percentile(processing_s_, p); }

nlohmann::ordered_json VisionStats::json() const {
  using json = nlohmann::ordered_json;
  const auto ms = [](double s) { return jsonNumber(s * 1e3); };
  json rejected = json::object();
  for (std::size_t k = 1; k < outcomes_.size(); ++k)
    if (static_cast<vision::FixOutcome>(k) != vision::FixOutcome::kNotTried)
      rejected[vision::toString(static_cast<vision::FixOutcome>(k))] = outcomes_[k];
  // Each matcher's own outcomes (a frame both tried counts in both).
  const auto byMatcher = [](const std::array<std::uint64_t, kOutcomes>& a) {
    json m = json::object();
    for (std::size_t k = 0; k < a.size(); ++k)
      if (a[k]) m[vision::toString(static_cast<vision::FixOutcome>(k))] = a[k];
    return m;
  };
  json method = json::object();
  for (std::size_t k = 1; k < methods_.size(); ++k)
    method[vision::toString(static_cast<vision::FixMethod>(k))] = methods_[k];
  json j = {
      {"frames", frames_},
      {"accepted", accepted()},
      {"rejected", rejected},
      {"method", method},
      {"pnp", byMatcher(pnp_outcomes_)},
      {"correlation", byMatcher(corr_outcomes_)},
      {"filter", {{"fused", fused_}, {"rejected_by_gate", filter_rejected_}, {"not_offered", not_offered_}}},
      {"over_textured_land",
       {{"frames", land_frames_},
        {"accepted", land_accepted_},
        {"availability",
         jsonNumber(land_frames_ ? static_cast<double>(land_accepted_) / static_cast<double>(land_frames_)
                                 : std::nan(""))},
        {"min_land_fraction", land_min},
        {"agl_m", {band_lo_m, band_hi_m}}}},
      {"featureless",
       {{"frames", featureless_frames_}, {"accepted", featureless_accepted_}, {"max_land_fraction", featureless_max}}},
      {"fix_error",
       {{"fixes", n_err_},
        {"sigma_h_m", jsonNumber(sigmaH())},
        {"drms_m", jsonNumber(drms())},
        {"max_h_m", jsonNumber(max_h_)},
        {"mean_nees2", jsonNumber(meanNees2())},
        {"mean_nees3", jsonNumber(meanNees())},
        {"fixes_3d", n_err3_},
        {"wrong", wrong_},
        {"wrong_rule", format("horizontal error over %g m or over %g sigma", wrong_m, wrong_sigma)},
        {"outside_band", {{"fixes", out_fixes_}, {"wrong", out_wrong_}, {"max_h_m", jsonNumber(out_max_h_)}}}}},
      {"processing_ms",
       {{"frames", processing_s_.size()},
        {"p50", ms(percentile(processing_s_, 50))},
        {"p90", ms(percentile(processing_s_, 90))},
        {"p99", ms(percentile(processing_s_, 99))},
        {"max", ms(percentile(processing_s_, 100))}}}};
  if (!render_s_.empty())
    j["render_ms"] = {{"p50", ms(percentile(render_s_, 50))}, {"p99", ms(percentile(render_s_, 99))}};
  return j;
}

std::string VisionStats::text() const {
  std::string out;
  out += format(
      "vision: %llu frames, %llu fixes accepted; over textured land at %.0f-%.0f m: %llu of %llu (%.1f %%);"
      " featureless frames: %llu accepted of %llu\n",
      static_cast<unsigned long long>(frames_), static_cast<unsigned long long>(accepted()), band_lo_m, band_hi_m,
      static_cast<unsigned long long>(land_accepted_), static_cast<unsigned long long>(land_frames_),
      land_frames_ ? 100.0 * static_cast<double>(land_accepted_) / static_cast<double>(land_frames_) : 0.0,
      static_cast<unsigned long long>(featureless_accepted_), static_cast<unsigned long long>(featureless_frames_));
  out += format("vision: fix error 1-sigma %.2f m per axis (DRMS %.2f m, max %.2f m, NEES(2) %.2f, %llu wrong) over"
                " %llu fixes (%llu by correlation, %llu by PnP); outside the band %llu fixes, %llu wrong, max %.2f m;"
                " processing p50 %.1f ms, p99 %.1f ms\n",
                sigmaH(), drms(), max_h_, meanNees2(), static_cast<unsigned long long>(wrong_),
                static_cast<unsigned long long>(n_err_),
                static_cast<unsigned long long>(methods_[static_cast<std::size_t>(vision::FixMethod::kCorrelation)]),
                static_cast<unsigned long long>(methods_[static_cast<std::size_t>(vision::FixMethod::kPnp)]),
                static_cast<unsigned long long>(out_fixes_), static_cast<unsigned long long>(out_wrong_), out_max_h_,
                1e3 * percentile(processing_s_, 50), 1e3 * percentile(processing_s_, 99));
  out += "vision: declined or rejected:";
  for (std::size_t k = 1; k < outcomes_.size(); ++k)
    if (outcomes_[k] && static_cast<vision::FixOutcome>(k) != vision::FixOutcome::kNotTried)
      out += format(" %s %llu", vision::toString(static_cast<vision::FixOutcome>(k)),
                    static_cast<unsigned long long>(outcomes_[k]));
  out += format("; the filter fused %llu, gated %llu\n", static_cast<unsigned long long>(fused_),
                static_cast<unsigned long long>(filter_rejected_));
  return out;
}

}  // namespace magvis::session
