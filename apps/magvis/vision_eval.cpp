#include "vision_eval.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "run_eval.hpp"

namespace magvis::app {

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
  out_.open(path);
  if (!out_) return Error{path + ": cannot be written"};
  out_ << "t_s,outcome,accepted,lat_deg,lon_deg,agl_m,land_fraction,cloud_fraction,features,window_landmarks,matches,"
          "inliers,rms_px,tilt_deg,err_n_m,err_e_m,err_d_m,sigma_n_m,sigma_e_m,sigma_d_m,processing_ms\n";
  out_.precision(10);
  return {};
}

void VisionLog::add(Time t, const vision::FixResult& r, const FrameScene& scene, const geo::Lla* truth,
                    const geo::Lla& prior) {
  if (!out_.is_open()) return;
  const double nan = std::nan("");
  Vec3 e(nan, nan, nan), sd(nan, nan, nan);
  if (r.accepted()) {
    if (truth) e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, *truth);
    sd = r.fix.cov_ned_m2.diagonal().cwiseSqrt();
  }
  const auto n = [](double v) { return jsonNumber(v); };
  const bool declined = r.outcome == vision::FixOutcome::kAltitudeRange || r.outcome == vision::FixOutcome::kPriorTooWide;
  out_ << t.seconds() << ',' << vision::toString(r.outcome) << ',' << (r.accepted() ? 1 : declined ? -1 : 0) << ','
       << n(prior.lat_rad * 180.0 / 3.14159265358979323846) << ',' << n(prior.lon_rad * 180.0 / 3.14159265358979323846)
       << ',' << (scene.known ? n(scene.agl_m) : "nan") << ',' << (scene.known ? n(scene.land_fraction) : "nan") << ',' << (scene.known ? n(scene.cloud_fraction) : "nan") << ','
       << r.features << ',' << r.window_landmarks << ',' << r.matches << ',' << r.inliers << ',' << n(r.rms_px) << ','
       << n(r.tilt_deg) << ',' << n(e.x()) << ',' << n(e.y()) << ',' << n(e.z()) << ',' << n(sd.x()) << ',' << n(sd.y())
       << ',' << n(sd.z()) << ',' << n(r.processing_s * 1e3) << '\n';
}

vision::PosePrior priorOf(const engine::Navigator& nav) {
  vision::PosePrior prior;
  prior.lla = nav.state().lla;
  prior.cov_ned_m2 = nav.P().block<3, 3>(filter::st::kPos.idx, filter::st::kPos.idx);
  prior.C_n_b = nav.state().C_n_b();
  prior.cov_tilt_rad2 = nav.P().block<3, 3>(filter::st::kAtt.idx, filter::st::kAtt.idx);
  return prior;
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
  if (r.accepted() && truth && in_band) {
    const Vec3 d = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, *truth);
    sum_n2_ += d.x() * d.x();
    sum_e2_ += d.y() * d.y();
    max_h_ = std::max(max_h_, std::hypot(d.x(), d.y()));
    sum_nees_ += d.dot(r.fix.cov_ned_m2.ldlt().solve(d));
    ++n_err_;
  }
}

double VisionStats::sigmaH() const {
  return n_err_ ? std::sqrt((sum_n2_ + sum_e2_) / (2.0 * static_cast<double>(n_err_))) : std::nan("");
}
double VisionStats::drms() const { return n_err_ ? std::sqrt((sum_n2_ + sum_e2_) / static_cast<double>(n_err_)) : std::nan(""); }
double VisionStats::meanNees() const { return n_err_ ? sum_nees_ / static_cast<double>(n_err_) : std::nan(""); }
double VisionStats::processingPercentile(double p) const { return percentile(processing_s_, p); }

std::string VisionStats::json(const char* in) const {
  std::ostringstream j;
  const auto ms = [](double s) { return jsonNumber(s * 1e3); };
  j << in << "\"frames\": " << frames_ << ",\n" << in << "\"accepted\": " << accepted() << ",\n" << in << "\"rejected\": {";
  bool first = true;
  for (std::size_t k = 1; k < outcomes_.size(); ++k) {
    j << (first ? "" : ", ") << "\"" << vision::toString(static_cast<vision::FixOutcome>(k)) << "\": " << outcomes_[k];
    first = false;
  }
  j << "},\n"
    << in << "\"filter\": {\"fused\": " << fused_ << ", \"rejected_by_gate\": " << filter_rejected_
    << ", \"not_offered\": " << not_offered_ << "},\n"
    << in << "\"over_textured_land\": {\"frames\": " << land_frames_ << ", \"accepted\": " << land_accepted_
    << ", \"availability\": "
    << jsonNumber(land_frames_ ? static_cast<double>(land_accepted_) / static_cast<double>(land_frames_) : std::nan(""))
    << ", \"min_land_fraction\": " << jsonNumber(land_min) << ", \"agl_m\": [" << jsonNumber(band_lo_m) << ", "
    << jsonNumber(band_hi_m) << "]},\n"
    << in << "\"featureless\": {\"frames\": " << featureless_frames_ << ", \"accepted\": " << featureless_accepted_
    << ", \"max_land_fraction\": " << jsonNumber(featureless_max) << "},\n"
    << in << "\"fix_error\": {\"fixes\": " << n_err_ << ", \"sigma_h_m\": " << jsonNumber(sigmaH())
    << ", \"drms_m\": " << jsonNumber(drms()) << ", \"max_h_m\": " << jsonNumber(max_h_)
    << ", \"mean_nees3\": " << jsonNumber(meanNees()) << "},\n"
    << in << "\"processing_ms\": {\"frames\": " << processing_s_.size() << ", \"p50\": " << ms(percentile(processing_s_, 50))
    << ", \"p90\": " << ms(percentile(processing_s_, 90)) << ", \"p99\": " << ms(percentile(processing_s_, 99))
    << ", \"max\": " << ms(percentile(processing_s_, 100)) << "}";
  if (!render_s_.empty())
    j << ",\n" << in << "\"render_ms\": {\"p50\": " << ms(percentile(render_s_, 50)) << ", \"p99\": "
      << ms(percentile(render_s_, 99)) << "}";
  return j.str();
}

void VisionStats::print() const {
  std::printf("vision: %llu frames, %llu fixes accepted; over textured land at %.0f-%.0f m: %llu of %llu (%.1f %%);"
              " featureless frames: %llu accepted of %llu\n",
              static_cast<unsigned long long>(frames_), static_cast<unsigned long long>(accepted()), band_lo_m,
              band_hi_m, static_cast<unsigned long long>(land_accepted_), static_cast<unsigned long long>(land_frames_),
              land_frames_ ? 100.0 * static_cast<double>(land_accepted_) / static_cast<double>(land_frames_) : 0.0,
              static_cast<unsigned long long>(featureless_accepted_), static_cast<unsigned long long>(featureless_frames_));
  std::printf("vision: fix error 1-sigma %.2f m per axis (DRMS %.2f m, max %.2f m, NEES(3) %.2f) over %llu fixes;"
              " processing p50 %.1f ms, p99 %.1f ms\n",
              sigmaH(), drms(), max_h_, meanNees(), static_cast<unsigned long long>(n_err_),
              1e3 * percentile(processing_s_, 50), 1e3 * percentile(processing_s_, 99));
  std::printf("vision: declined or rejected:");
  for (std::size_t k = 1; k < outcomes_.size(); ++k)
    if (outcomes_[k]) std::printf(" %s %llu", vision::toString(static_cast<vision::FixOutcome>(k)),
                                  static_cast<unsigned long long>(outcomes_[k]));
  std::printf("; the filter fused %llu, gated %llu\n", static_cast<unsigned long long>(fused_),
              static_cast<unsigned long long>(filter_rejected_));
}

vision::FixResult locateRendered(vision::FixWorker& worker, const sim::FrameRenderer& renderer,
                                 const ins::NavState& truth, std::uint64_t index, Time exposure,
                                 const vision::PosePrior& prior, VisionStats& stats, VisionLog& log) {
  auto scene = std::make_shared<FrameScene>();
  const sim::FrameRenderer* r = &renderer;
  const vision::FixResult res = worker
                                    .submit(
                                        [r, truth, index, scene] {
                                          const auto t0 = std::chrono::steady_clock::now();
                                          sim::RenderedFrame fr = r->render(truth, index);
                                          *scene = FrameScene{true, fr.agl_m, fr.land_fraction, fr.cloud_fraction,
                                                              std::chrono::duration<double>(
                                                                  std::chrono::steady_clock::now() - t0)
                                                                  .count()};
                                          return std::move(fr.image);
                                        },
                                        exposure, prior)
                                    .get();
  stats.add(res, *scene, &truth.lla);
  log.add(exposure, res, *scene, &truth.lla, prior.lla);
  return res;
}

bool offerFix(engine::Engine& e, const vision::FixResult& r, bool offer, VisionStats& stats) {
  if (!r.accepted()) return false;
  if (!offer) {
    stats.notOffered();
    return false;
  }
  const auto fused_count = [&] { return e.accounting().count(engine::Sensor::kPositionFix, engine::Outcome::kFused); };
  const std::uint64_t before = fused_count();
  e.push(r.fix);
  const bool fused = fused_count() > before;
  stats.engineOutcome(fused);
  return fused;
}

}  // namespace magvis::app
