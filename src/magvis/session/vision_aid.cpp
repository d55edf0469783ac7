#include "magvis/session/vision_aid.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "magvis/sim/camera_sim.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::session {

Result<Frame> RenderedFrames::frame(const CameraFrameInfo& info, const std::optional<ins::NavState>& truth) const {
  if (!truth) return Error{"rendered camera frame " + std::to_string(info.seq) + ": no truth at its exposure"};
  const auto t0 = std::chrono::steady_clock::now();
  sim::RenderedFrame fr = renderer_->render(*truth, info.seq);
  Frame f;
  f.scene = FrameScene{true, fr.agl_m, fr.land_fraction, fr.cloud_fraction,
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
  f.image = std::move(fr.image);
  return f;
}

Result<std::unique_ptr<FrameFolder>> FrameFolder::open(const std::string& dir) {
  const std::string list = dir + "/frames.csv";
  std::ifstream in(list);
  if (!in) return Error{list + ": cannot be read (a frame folder lists its images in frames.csv: t_s,file)"};
  std::unique_ptr<FrameFolder> f(new FrameFolder());
  f->dir_ = dir;
  std::string line;
  if (!std::getline(in, line) || line.rfind("t_s,file", 0) != 0)
    return Error{list + ": line 1: expected the header 't_s,file', got '" + line + "'"};
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos)
      return Error{list + ": line " + std::to_string(n) + ": expected t_s,file: '" + line + "'"};
    const std::string ts = line.substr(0, comma);
    char* end = nullptr;
    const double t = std::strtod(ts.c_str(), &end);
    if (end == ts.c_str() || *end != '\0' || !(std::abs(t) <= 1e9))
      return Error{list + ": line " + std::to_string(n) + ", column t_s: '" + ts +
                   "' is not a time in seconds (finite, within ±1e9 s)"};
    const Time tt = Time::fromSeconds(t);
    if (!f->times_.empty() && !(f->times_.back() < tt))
      return Error{list + ": line " + std::to_string(n) + ", column t_s: " + ts + " s is not after the previous frame"};
    std::string file = line.substr(comma + 1);
    if (!file.empty() && file.back() == '\r') file.pop_back();
    if (file.empty()) return Error{list + ": line " + std::to_string(n) + ", column file: empty"};
    f->times_.push_back(tt);
    f->files_.push_back(file);
  }
  return f;
}

Result<Frame> FrameFolder::frame(const CameraFrameInfo& info, const std::optional<ins::NavState>&) const {
  const auto it = std::lower_bound(times_.begin(), times_.end(), info.t);
  if (it == times_.end() || *it != info.t)
    return Error{dir_ + "/frames.csv: no frame at t = " + info.t.toString() + " s"};
  const std::string path = dir_ + "/" + files_[static_cast<std::size_t>(it - times_.begin())];
  auto img = vision::readImageFile(path);
  if (!img) return img.error();
  Frame f;
  f.image = std::move(*img);
  return f;
}

vision::PosePrior priorOf(const engine::Navigator& nav) {
  vision::PosePrior prior;
  prior.lla = nav.state().lla;
  prior.cov_ned_m2 = nav.P().block<3, 3>(filter::st::kPos.idx, filter::st::kPos.idx);
  prior.C_n_b = nav.state().C_n_b();
  prior.cov_tilt_rad2 = nav.P().block<3, 3>(filter::st::kAtt.idx, filter::st::kAtt.idx);
  return prior;
}

Result<std::unique_ptr<VisionAid>> VisionAid::create(std::shared_ptr<const FrameSource> frames,
                                                     const vision::Camera& camera,
                                                     std::shared_ptr<const vision::LandmarkStore> landmarks,
                                                     const VisionAidOptions& o) {
  if (!(o.latency_s >= 0.0 && o.latency_s <= 60.0))
    return Error{"vision latency " + std::to_string(o.latency_s) + " s: expected in [0, 60] s"};
  std::unique_ptr<VisionAid> v(new VisionAid());
  v->o_ = o;
  v->frames_ = std::move(frames);
  v->landmarks_ = std::move(landmarks);
  v->worker_ = std::make_unique<vision::FixWorker>(vision::FixEstimator(camera, v->landmarks_, o.fix));
  if (!o.log_path.empty())
    if (auto r = v->log_.open(o.log_path); !r) return r.error();
  return v;
}

VisionAid::~VisionAid() = default;

void VisionAid::expose(const CameraFrameInfo& f, const std::optional<ins::NavState>& truth,
                       const vision::PosePrior& prior, bool offer) {
  Pending p;
  p.exposure = f.t;
  p.available = f.t + Time::fromSeconds(o_.latency_s);
  p.offer = offer;
  if (truth) p.truth = truth->lla;
  p.prior = prior.lla;
  p.frame = std::make_shared<Frame>();
  p.error = std::make_shared<std::string>();
  const FrameSource* src = frames_.get();
  p.result = worker_->submit(
      [src, f, truth, frame = p.frame, error = p.error] {
        auto r = src->frame(f, truth);
        if (!r) {
          *error = r.error().message;
          return vision::GrayImage();
        }
        *frame = std::move(*r);
        return std::move(frame->image);
      },
      f.t, prior);
  pending_.push_back(std::move(p));
}

VisionAid::Ready VisionAid::score(Pending& p) {
  Ready r;
  r.result = p.result.get();
  if (!p.error->empty() && frame_error_.empty()) frame_error_ = *p.error;
  const geo::Lla* truth = p.truth ? &*p.truth : nullptr;
  stats_.add(r.result, p.frame->scene, truth);
  log_.add(p.exposure, r.result, p.frame->scene, truth, p.prior);
  r.offer = p.offer && r.result.accepted();
  if (r.result.accepted() && !p.offer) stats_.notOffered();
  if (r.offer) shareGeoreferenceError(r.result.fix);
  return r;
}

Mat3 fusedFixCovariance(const Mat3& cov, double spacing_m, double length_m, double sigma_m) {
  if (!(length_m > 0.0) || !(sigma_m > 0.0) || !(spacing_m < length_m)) return cov;
  const double n = std::min(length_m / std::max(spacing_m, 1e-3), 100.0);
  Mat3 out = cov;
  out.topLeftCorner<2, 2>() += (n - 1.0) * sigma_m * sigma_m * Mat2::Identity();
  return out;
}

void VisionAid::shareGeoreferenceError(PositionFix& fix) {
  const geo::Lla here{fix.lat_rad, fix.lon_rad, fix.h_m};
  if (last_offered_) {
    const Vec3 d = geo::llaToNed(here, *last_offered_);
    fix.cov_ned_m2 = fusedFixCovariance(fix.cov_ned_m2, std::hypot(d.x(), d.y()), o_.fix.georef_length_m,
                                        o_.fix.georef_sigma_m);
  }
  last_offered_ = here;
}

std::vector<VisionAid::Ready> VisionAid::collect(Time now) {
  std::vector<Ready> out;
  while (!pending_.empty() && !(now < pending_.front().available)) {
    out.push_back(score(pending_.front()));
    pending_.pop_front();
  }
  return out;
}

std::vector<VisionAid::Ready> VisionAid::drain() {
  std::vector<Ready> out;
  while (!pending_.empty()) {
    out.push_back(score(pending_.front()));
    pending_.pop_front();
  }
  return out;
}

}  // namespace magvis::session
