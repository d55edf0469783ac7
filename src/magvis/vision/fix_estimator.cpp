#include "magvis/vision/fix_estimator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/vision/detail/cv_features.hpp"

namespace magvis::vision {

const char* toString(FixOutcome o) {
  switch (o) {
    case FixOutcome::kAccepted: return "accepted";
    case FixOutcome::kAltitudeRange: return "altitude_range";
    case FixOutcome::kPriorTooWide: return "prior_too_wide";
    case FixOutcome::kNoLandmarks: return "no_landmarks";
    case FixOutcome::kFewFeatures: return "few_features";
    case FixOutcome::kFewMatches: return "few_matches";
    case FixOutcome::kPnpFailed: return "pnp_failed";
    case FixOutcome::kFewInliers: return "few_inliers";
    case FixOutcome::kReprojection: return "reprojection";
    case FixOutcome::kAttitude: return "attitude";
    case FixOutcome::kAltitude: return "altitude";
    case FixOutcome::kOutsideWindow: return "outside_window";
    case FixOutcome::kInlierSpread: return "inlier_spread";
    case FixOutcome::kWeakGeometry: return "weak_geometry";
    case FixOutcome::kNoReference: return "no_reference";
    case FixOutcome::kCorrFootprint: return "corr_footprint";
    case FixOutcome::kCorrEdge: return "corr_edge";
    case FixOutcome::kCorrFlat: return "corr_flat";
    case FixOutcome::kCorrRepeated: return "corr_repeated";
    case FixOutcome::kCorrUnstructured: return "corr_unstructured";
    case FixOutcome::kNotTried: return "not_tried";
    case FixOutcome::kCount: break;
  }
  return "?";
}

const char* toString(FixMethod m) {
  switch (m) {
    case FixMethod::kNone: return "none";
    case FixMethod::kPnp: return "pnp";
    case FixMethod::kCorrelation: return "correlation";
  }
  return "?";
}

const char* toString(Matcher m) {
  switch (m) {
    case Matcher::kFeatures: return "features";
    case Matcher::kCorrelation: return "correlation";
    case Matcher::kCombined: return "combined";
  }
  return "?";
}

struct FixEstimator::Impl {
  cv::Ptr<cv::Feature2D> detector;
  cv::Ptr<cv::DescriptorMatcher> matcher;
  cv::Mat K, D;
  // Buffers kept between frames (one estimator per thread).
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc, win_desc;
  std::vector<std::vector<cv::DMatch>> knn;
  std::vector<cv::DMatch> good;  ///< ratio-test survivors (query = frame keypoint, train = window landmark)
  struct Cand {
    float response;
    int tile, index;
    double n, e;  ///< horizontal position about the prior [m]
  };
  std::vector<int> cell_start, cell_items, lm_cell, feat_cell, feat_order, train_map;
  std::vector<cv::Point2f> pts, pts_und;
  cv::Mat q_buf, t_buf;
  std::vector<Cand> cand;
  std::vector<int> best_of_landmark;
};

FixEstimator::FixEstimator(Camera camera, std::shared_ptr<const LandmarkStore> landmarks, FixOptions o)
    : cam_(std::move(camera)), lm_(std::move(landmarks)), o_(std::move(o)), impl_(std::make_unique<Impl>()) {
  // The frame is described like the reference tiles (the store's detector
  // settings), only the feature count differs.
  DetectorOptions d = lm_->detector();
  d.max_features = o_.detector.max_features;
  impl_->detector = detail::makeFeature2D(d, d.max_features);
  const bool binary = d.kind != DetectorKind::kSift;
  impl_->matcher = cv::makePtr<cv::BFMatcher>(binary ? cv::NORM_HAMMING : cv::NORM_L2, false);
  const Intrinsics& k = cam_.intrinsics();
  impl_->K = (cv::Mat_<double>(3, 3) << k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
  impl_->D = (cv::Mat_<double>(1, 5) << k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]);
}

FixEstimator::FixEstimator(FixEstimator&&) noexcept = default;
FixEstimator& FixEstimator::operator=(FixEstimator&&) noexcept = default;
FixEstimator::~FixEstimator() = default;

namespace {

double maxEig2(const Mat2& P) {
  const double a = P(0, 0), b = 0.5 * (P(0, 1) + P(1, 0)), c = P(1, 1);
  return 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
}

double maxEig3(const Mat3& P) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (P + P.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues()(2);
}

// Horizontal (north, east) distance of q from the segment a-b.
double segmentDistance(const Vec2& q, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double s = l2 > 0.0 ? std::clamp((q - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (q - (a + s * ab)).norm();
}

// The search window: the convex footprint quadrilateral (north, east) grown by d.
struct Window {
  std::array<Vec2, 4> q;
  double d = 0.0, orient = 1.0;
  Vec2 lo, hi;  // bounding box, grown
  bool contains(const Vec2& p) const {
    if (p.x() < lo.x() || p.y() < lo.y() || p.x() > hi.x() || p.y() > hi.y()) return false;
    bool inside = true;
    for (int i = 0; i < 4 && inside; ++i) {
      const Vec2 e = q[static_cast<std::size_t>((i + 1) % 4)] - q[static_cast<std::size_t>(i)];
      const Vec2 w = p - q[static_cast<std::size_t>(i)];
      inside = orient * (e.x() * w.y() - e.y() * w.x()) >= 0.0;
    }
    if (inside) return true;
    for (int i = 0; i < 4; ++i)
      if (segmentDistance(p, q[static_cast<std::size_t>(i)], q[static_cast<std::size_t>((i + 1) % 4)]) <= d)
        return true;
    return false;
  }
};

// Normal equations of the weighted reprojection residuals of the inliers at
// the pose (R = C_c_n, c) with respect to (δθ, c): C_n_c = exp([δθ×]) Ĉ_n_c,
// x_c = Ĉ_c_n (I − [δθ×])(X − c), residuals on undistorted pixels, weight
// 1/(var_i · scale). Adds into H and g; returns Σ w r², or NaN when a point is
// behind the camera.
double normalEquations(const Intrinsics& K, const std::vector<cv::Point3d>& obj, const std::vector<Vec2>& obs,
                       const std::vector<double>& var, double scale, const Mat3& R, const Vec3& c,
                       Eigen::Matrix<double, 6, 6>& H, Eigen::Matrix<double, 6, 1>& g) {
  double rr = 0.0;
  for (std::size_t i = 0; i < obj.size(); ++i) {
    const Vec3 dn = Vec3(obj[i].x, obj[i].y, obj[i].z) - c;
    const Vec3 xc = R * dn;
    if (!(xc.z() > 0.0)) return std::nan("");
    const double iz = 1.0 / xc.z();
    Eigen::Matrix<double, 2, 3> dp;
    dp << K.fx * iz, 0.0, -K.fx * xc.x() * iz * iz, 0.0, K.fy * iz, -K.fy * xc.y() * iz * iz;
    Eigen::Matrix<double, 2, 6> J;
    J.leftCols<3>() = dp * R * geo::skew(dn);
    J.rightCols<3>() = -dp * R;
    const Vec2 r = obs[i] - Vec2(K.fx * xc.x() * iz + K.cx, K.fy * xc.y() * iz + K.cy);
    const double w = 1.0 / (var[i] * scale);
    rr += w * r.squaredNorm();
    H.noalias() += w * J.transpose() * J;
    g.noalias() += w * J.transpose() * r;
  }
  return rr;
}

Mat3 toEigen(const cv::Mat& m) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m.at<double>(i, j);
  return r;
}

}  // namespace

// The prior's camera pose over the terrain and the search window (steps 1-2).
struct FixEstimator::Plan {
  Vec2 p0;  ///< the prior's reference pixel
  double depth = 0.0;
  Mat3 C_n_c0;   ///< the prior's camera attitude
  Vec3 c_prior;  ///< the prior's camera centre [m, NED about the prior position]
  Window win;
};

// The cells of side ≥ ρ over the window's grown bounding box in which
// landmarks and features are bucketed for guided matching (step 5).
struct FixEstimator::MatchGrid {
  Vec2 lo;             ///< the bounding box's (north, east) corner [m about the prior]
  double cell = 0.0;   ///< cell side [m]
  int nx = 1, ny = 1;  ///< cells north, east
  void cellOf(double n, double e, int& cx, int& cy) const {
    cx = static_cast<int>(std::floor((n - lo.x()) / cell));
    cy = static_cast<int>(std::floor((e - lo.y()) / cell));
  }
};

// 2D-3D correspondences, one per landmark (step 5), or their RANSAC inliers (step 7).
struct FixEstimator::Correspondences {
  std::vector<cv::Point3d> obj;  ///< landmark [m, local NED about the prior position]
  std::vector<cv::Point2d> pix;  ///< frame keypoint [distorted pixels]
  std::vector<double> var;       ///< relative variance of the match [frame pixels²]
};

// The PnP pose in OpenCV's form, x_c = R x_n + t with rvec the rotation vector of R = C_c_n, and the RANSAC inliers.
struct FixEstimator::PnpSolution {
  cv::Mat rvec, tvec;
  std::vector<int> inliers;  ///< indices into the correspondences
};

// The camera pose x_c = R (x_n − c) (R = C_c_n, c the camera centre [m, NED
// about the prior position]) and the weighted normal equations at it (step 8).
struct FixEstimator::Pose {
  Mat3 R;
  Vec3 c;
  Mat<6, 6> H;      ///< Jᵀ W J with respect to (δθ, c)
  double rr = 0.0;  ///< Σ w r² [-]
};

FixOutcome FixEstimator::screen(const PosePrior& prior) const {
  Plan plan;
  return planWindow(prior, plan);
}

FixResult FixEstimator::estimate(const GrayImage& frame, Time exposure, const PosePrior& prior) const {
  const auto t_start = std::chrono::steady_clock::now();
  detail::cpuOnly();
  FixResult res;
  auto finish = [&](FixOutcome o) {
    res.outcome = o;
    res.processing_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() -
                       res.tile_build_s;
    res.fix.processing_s = res.processing_s;
    return res;
  };
  Plan plan;
  if (const FixOutcome o = planWindow(prior, plan); o != FixOutcome::kAccepted) return finish(o);
  FixOutcome outcome = FixOutcome::kNotTried;
  if (o_.matcher != Matcher::kFeatures) {
    res.corr_outcome = estimateByCorrelation(frame, exposure, prior, res);
    outcome = res.corr_outcome;
  }
  if (o_.matcher != Matcher::kCorrelation && res.corr_outcome != FixOutcome::kAccepted) {
    res.pnp_outcome = estimateByFeatures(frame, exposure, prior, plan, res);
    if (res.pnp_outcome == FixOutcome::kAccepted || o_.matcher == Matcher::kFeatures) outcome = res.pnp_outcome;
  }
  if (outcome != FixOutcome::kAccepted) return finish(outcome);
  res.method = res.corr_outcome == FixOutcome::kAccepted ? FixMethod::kCorrelation : FixMethod::kPnp;
  FixResult out = finish(FixOutcome::kAccepted);
  out.fix.available = exposure + Time::fromSeconds(out.processing_s);
  return out;
}

const ReferenceImagery* FixEstimator::reference() const { return lm_->imagery().get(); }

FixOutcome FixEstimator::estimateByCorrelation(const GrayImage& frame, Time exposure, const PosePrior& prior,
                                               FixResult& res) const {
  const ReferenceImagery* ref = reference();
  if (!ref) return FixOutcome::kNoReference;
  AreaFixOptions ao = o_.correlation;
  ao.window_sigma = o_.window_sigma;
  ao.window_margin_m = o_.window_margin_m;
  ao.max_window_m = o_.max_window_m;
  ao.georef_sigma_m = o_.georef_sigma_m;
  const AreaFix a = locateByCorrelation(frame, cam_, prior, *ref, ao);
  // A simulator's reference is drawn on demand: not a deployment's cost (as tiles built on demand).
  if (ref->synthetic()) res.tile_build_s += a.reference_read_s;
  res.corr_peak = a.correlation.peak;
  res.corr_psr = a.correlation.psr;
  res.corr_second = a.correlation.second_ratio;
  res.corr_structure = a.correlation.structure;
  if (!a.found) {
    if (a.reason == "prior") return FixOutcome::kPriorTooWide;
    if (a.reason == "edge") return FixOutcome::kCorrEdge;
    if (a.reason == "repeated") return FixOutcome::kCorrRepeated;
    if (a.reason == "flat") return FixOutcome::kCorrFlat;
    if (a.reason == "unstructured") return FixOutcome::kCorrUnstructured;
    return FixOutcome::kCorrFootprint;  // "footprint", "size"
  }
  // The same gate on the fix's geometry as the PnP's.
  if (const FixOutcome o = gateGeometry(a.fix.cov_ned_m2); o != FixOutcome::kAccepted) return o;
  res.fix = a.fix;
  res.fix.t = exposure;
  res.fix.source = 2;
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::estimateByFeatures(const GrayImage& frame, Time exposure, const PosePrior& prior,
                                            const Plan& plan, FixResult& res) const {
  const auto failed = [](FixOutcome o) { return o != FixOutcome::kAccepted; };
  TileSet tiles;
  if (const FixOutcome o = windowLandmarks(prior, plan, tiles, res); failed(o)) return o;
  gatherWindowDescriptors(tiles);
  if (const FixOutcome o = detectFeatures(frame, res); failed(o)) return o;
  const MatchGrid grid = matchGrid(prior, plan);
  bucketLandmarks(grid);
  bucketFeatures(plan, grid);
  if (const FixOutcome o = matchByCell(grid); failed(o)) return o;
  Correspondences all;
  if (const FixOutcome o = oneMatchPerLandmark(prior, plan, tiles, all, res); failed(o)) return o;
  PnpSolution pnp;
  if (const FixOutcome o = pnpRansac(plan, all, pnp, res); failed(o)) return o;
  Correspondences in;
  if (const FixOutcome o = refineLm(all, pnp, in, res); failed(o)) return o;
  std::vector<Vec2> obs;
  Pose pose;
  if (const FixOutcome o = weightedRefinement(in, pnp, obs, pose); failed(o)) return o;
  double s2 = 0.0;
  Mat<6, 6> S;
  if (const FixOutcome o = poseCovariance(pose, in.obj.size(), s2, S); failed(o)) return o;
  if (const FixOutcome o = gatePose(prior, plan, pose, S, res); failed(o)) return o;
  if (const FixOutcome o = gateInlierSpread(in, res); failed(o)) return o;
  // The camera-only fix, replaced by the attitude-aided one (step 10b) when use_attitude_prior.
  Vec3 p_fix = aircraftPosition(prior, pose.c);
  Mat3 cov_fix = S.bottomRightCorner<3, 3>();
  if (o_.use_attitude_prior) {
    if (const FixOutcome o = attitudeAidedPose(prior, in, obs, s2, pose, p_fix, cov_fix); failed(o)) return o;
  }
  if (const FixOutcome o = gateGeometry(cov_fix); failed(o)) return o;
  writeFix(prior, exposure, p_fix, cov_fix, res);
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::planWindow(const PosePrior& prior, Plan& p) const {
  const GeoReference& geo = lm_->georef();
  // (1) Height over the terrain under the prior.
  p.p0 = geo.toPixel(prior.lla.lat_rad, prior.lla.lon_rad);
  const double agl = prior.lla.h_m - geo.heightAt(p.p0.x(), p.p0.y());
  if (!(agl >= o_.min_agl_m && agl <= o_.max_agl_m)) return FixOutcome::kAltitudeRange;

  // (2) Search window: the footprint predicted from the prior pose on the flat
  // terrain plane under the prior, in local NED about the prior position,
  // grown by window_sigma × the largest horizontal 1σ + window_margin_m.
  const Mounting& mount = cam_.mounting();
  const Intrinsics& K = cam_.intrinsics();
  const Mat3 C_n_c0 = prior.C_n_b * mount.C_b_c;
  p.C_n_c0 = C_n_c0;
  const Vec3 c_prior = prior.C_n_b * mount.l_b_c;  // camera centre [m, NED about the prior]
  p.c_prior = c_prior;
  const double depth = agl - c_prior.z();
  p.depth = depth;
  if (!(depth > 0.0)) return FixOutcome::kAltitudeRange;
  Window& win = p.win;
  const std::array<Vec2, 4> corners = {Vec2(0.0, 0.0), Vec2(K.width - 1.0, 0.0), Vec2(K.width - 1.0, K.height - 1.0),
                                       Vec2(0.0, K.height - 1.0)};
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec3 r = C_n_c0 * cam_.ray(corners[i]);
    if (!(r.z() > 1e-3)) return FixOutcome::kPriorTooWide;  // the corner ray misses the ground
    win.q[i] = (c_prior + (depth / r.z()) * r).head<2>();
  }
  const Mat2 P_h = prior.cov_ned_m2.topLeftCorner<2, 2>();
  const double sigma_h = std::sqrt(std::max(maxEig2(P_h), 0.0));
  win.d = o_.window_sigma * sigma_h + o_.window_margin_m;
  const Vec2 centre = 0.25 * (win.q[0] + win.q[1] + win.q[2] + win.q[3]);
  double half = 0.0;
  win.lo = win.hi = win.q[0];
  for (const Vec2& q : win.q) {
    half = std::max(half, (q - centre).cwiseAbs().maxCoeff());
    win.lo = win.lo.cwiseMin(q);
    win.hi = win.hi.cwiseMax(q);
  }
  half += win.d;
  if (!std::isfinite(half) || half > o_.max_window_m) return FixOutcome::kPriorTooWide;
  win.lo.array() -= win.d;
  win.hi.array() += win.d;
  {
    const Vec2 e1 = win.q[1] - win.q[0], e2 = win.q[2] - win.q[1];
    win.orient = (e1.x() * e2.y() - e1.y() * e2.x()) >= 0.0 ? 1.0 : -1.0;
  }

  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::windowLandmarks(const PosePrior& prior, const Plan& plan, TileSet& tiles,
                                         FixResult& res) const {
  Impl& im = *impl_;
  const GeoReference& geo = lm_->georef();
  const Vec2& p0 = plan.p0;
  const Window& win = plan.win;
  // (3) Tiles under the window's bounding box, landmarks inside the window.
  const TileGrid& grid = lm_->grid();
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int i = 0; i < 4; ++i) {
    const Vec3 ne((i & 1) ? win.hi.x() : win.lo.x(), (i & 2) ? win.hi.y() : win.lo.y(), 0.0);
    const geo::Lla c = geo::nedToLla(ne, prior.lla);
    const Vec2 px = geo.toPixel(c.lat_rad, c.lon_rad);
    xmin = std::min(xmin, px.x());
    xmax = std::max(xmax, px.x());
    ymin = std::min(ymin, px.y());
    ymax = std::max(ymax, px.y());
  }
  const double T = grid.tile_px;
  const int tc0 = std::max(0, static_cast<int>(std::floor(xmin / T))),
            tc1 = std::min(grid.tileCols() - 1, static_cast<int>(std::floor(xmax / T)));
  const int tr0 = std::max(0, static_cast<int>(std::floor(ymin / T))),
            tr1 = std::min(grid.tileRows() - 1, static_cast<int>(std::floor(ymax / T)));
  // Pixel -> (north, east) about the prior, linearised at the prior's pixel
  // (exact for local grids; the world-file curvature over 2 km is < 1 cm).
  auto neOf = [&](double x, double y) {
    double la = 0.0, lo = 0.0;
    geo.toLatLon(x, y, la, lo);
    return Vec2(geo::llaToNed(geo::Lla{la, lo, prior.lla.h_m}, prior.lla).head<2>());
  };
  const Vec2 ne0 = neOf(p0.x(), p0.y());
  Mat2 A;
  A.col(0) = neOf(p0.x() + 1.0, p0.y()) - ne0;
  A.col(1) = neOf(p0.x(), p0.y() + 1.0) - ne0;

  im.cand.clear();
  for (int tr = tr0; tr <= tr1; ++tr)
    for (int tc = tc0; tc <= tc1; ++tc) {
      const std::size_t built = lm_->tilesBuilt();
      const auto t_tile = std::chrono::steady_clock::now();
      auto t = lm_->tile(tr, tc);
      if (lm_->tilesBuilt() != built)  // built now: the offline database's work, not the frame's
        res.tile_build_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_tile).count();
      if (!t) continue;
      ++res.tiles;
      const int ti = static_cast<int>(tiles.size());
      for (int i = 0; i < static_cast<int>(t->landmarks.size()); ++i) {
        const Landmark& l = t->landmarks[static_cast<std::size_t>(i)];
        const Vec2 ne = ne0 + A * Vec2(l.x - p0.x(), l.y - p0.y());
        if (win.contains(ne)) im.cand.push_back({l.response, ti, i, ne.x(), ne.y()});
      }
      tiles.push_back(std::move(t));
    }
  if (im.cand.empty()) return FixOutcome::kNoLandmarks;
  auto stronger = [](const Impl::Cand& a, const Impl::Cand& b) {
    if (a.response != b.response) return a.response > b.response;
    return a.tile != b.tile ? a.tile < b.tile : a.index < b.index;
  };
  if (static_cast<int>(im.cand.size()) > o_.max_window_landmarks) {
    std::nth_element(im.cand.begin(), im.cand.begin() + o_.max_window_landmarks, im.cand.end(), stronger);
    im.cand.resize(static_cast<std::size_t>(std::max(o_.max_window_landmarks, 0)));
  }
  if (im.cand.empty()) return FixOutcome::kNoLandmarks;
  res.window_landmarks = static_cast<int>(im.cand.size());
  return FixOutcome::kAccepted;
}

void FixEstimator::gatherWindowDescriptors(const TileSet& tiles) const {
  Impl& im = *impl_;
  const int n = static_cast<int>(im.cand.size());
  const Descriptors& d0 = tiles[static_cast<std::size_t>(im.cand[0].tile)]->desc;
  const int type = d0.binary ? CV_8U : CV_32F;
  const std::size_t row_bytes = static_cast<std::size_t>(d0.cols) * (d0.binary ? 1u : 4u);
  im.win_desc.create(n, d0.cols, type);
  for (int k = 0; k < n; ++k) {
    const Impl::Cand& c = im.cand[static_cast<std::size_t>(k)];
    const Descriptors& d = tiles[static_cast<std::size_t>(c.tile)]->desc;
    std::memcpy(im.win_desc.ptr(k), d.bytes.data() + static_cast<std::size_t>(c.index) * row_bytes, row_bytes);
  }
}

FixOutcome FixEstimator::detectFeatures(const GrayImage& frame, FixResult& res) const {
  Impl& im = *impl_;
  // (4) Frame features.
  if (frame.empty() || frame.rows < kMinFramePx || frame.cols < kMinFramePx) return FixOutcome::kFewFeatures;
  const cv::Mat img(frame.rows, frame.cols, CV_8UC1, const_cast<std::uint8_t*>(frame.px.data()));
  detail::detectAndDescribe(*im.detector, lm_->detector().kind, img, cv::Mat(), o_.detector.max_features, im.kps,
                            im.desc);
  res.features = static_cast<int>(im.kps.size());
  if (res.features < o_.min_features || im.desc.empty()) return FixOutcome::kFewFeatures;
  return FixOutcome::kAccepted;
}

FixEstimator::MatchGrid FixEstimator::matchGrid(const PosePrior& prior, const Plan& plan) const {
  const Window& win = plan.win;
  const double depth = plan.depth;
  // (5) Guided matching: each feature is compared only with the landmarks near
  // the ground point its ray meets from the prior pose, within
  //   ρ = d + window_sigma (σ_D tan θ_max + σ_tilt r²_max / depth)
  // (d: the window growth; θ_max, r_max: the largest off-nadir angle and
  // slant range of the footprint corners), the same allowance the window has.
  // Landmarks are bucketed in cells of side ≥ ρ; a feature is matched with
  // cv::BFMatcher against the 3 × 3 cells around its own, two nearest,
  // Lowe's ratio test; then one feature per landmark (the closest). Against
  // the whole window (~6000 landmarks) the brute-force match would take
  // ~90 % of the frame time for no gain: the prior already rules the rest out.
  double tan_max = 0.0, range2_max = 0.0;
  for (const Vec2& q : win.q) {
    const Vec2 h = q - plan.c_prior.head<2>();
    tan_max = std::max(tan_max, h.norm() / depth);
    range2_max = std::max(range2_max, h.squaredNorm() + depth * depth);
  }
  const double sigma_tilt = std::sqrt(std::max(maxEig3(prior.cov_tilt_rad2), 0.0));
  const double rho = win.d + o_.window_sigma * (std::sqrt(std::max(prior.cov_ned_m2(2, 2), 0.0)) * tan_max +
                                                sigma_tilt * range2_max / depth);
  const Vec2 ext = win.hi - win.lo;
  MatchGrid g;
  g.lo = win.lo;
  g.cell = std::max({rho, ext.maxCoeff() / 32.0, 1.0});
  g.nx = std::max(1, static_cast<int>(std::ceil(ext.x() / g.cell)));
  g.ny = std::max(1, static_cast<int>(std::ceil(ext.y() / g.cell)));
  return g;
}

void FixEstimator::bucketLandmarks(const MatchGrid& g) const {
  Impl& im = *impl_;
  const int nx = g.nx, ny = g.ny;
  // Landmarks by cell (counting sort).
  const std::size_t ncell = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  im.cell_start.assign(ncell + 1, 0);
  std::vector<int>& lm_cell = im.lm_cell;
  lm_cell.resize(im.cand.size());
  for (std::size_t k = 0; k < im.cand.size(); ++k) {
    int cx = 0, cy = 0;
    g.cellOf(im.cand[k].n, im.cand[k].e, cx, cy);
    cx = std::clamp(cx, 0, nx - 1);
    cy = std::clamp(cy, 0, ny - 1);
    lm_cell[k] = cx * ny + cy;
    ++im.cell_start[static_cast<std::size_t>(lm_cell[k]) + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) im.cell_start[c + 1] += im.cell_start[c];
  im.cell_items.resize(im.cand.size());
  {
    std::vector<int> fill(im.cell_start.begin(), im.cell_start.end() - 1);
    for (std::size_t k = 0; k < im.cand.size(); ++k)
      im.cell_items[static_cast<std::size_t>(fill[static_cast<std::size_t>(lm_cell[k])]++)] = static_cast<int>(k);
  }
}

void FixEstimator::bucketFeatures(const Plan& plan, const MatchGrid& g) const {
  Impl& im = *impl_;
  const int nx = g.nx, ny = g.ny;
  const double depth = plan.depth;
  // Features by the cell of their predicted ground point.
  im.pts.resize(im.kps.size());
  for (std::size_t i = 0; i < im.kps.size(); ++i) im.pts[i] = im.kps[i].pt;
  cv::undistortPoints(im.pts, im.pts_und, im.K, im.D);
  im.feat_cell.assign(im.kps.size(), -1);
  im.feat_order.clear();
  for (std::size_t i = 0; i < im.kps.size(); ++i) {
    const Vec3 r = plan.C_n_c0 * Vec3(im.pts_und[i].x, im.pts_und[i].y, 1.0);
    if (!(r.z() > 1e-6)) continue;
    const Vec2 ne = plan.c_prior.head<2>() + depth / r.z() * r.head<2>();
    int cx = 0, cy = 0;
    g.cellOf(ne.x(), ne.y(), cx, cy);
    if (cx < -1 || cy < -1 || cx > nx || cy > ny) continue;  // no landmark cell within reach
    im.feat_cell[i] = std::clamp(cx, 0, nx - 1) * ny + std::clamp(cy, 0, ny - 1);
    im.feat_order.push_back(static_cast<int>(i));
  }
  std::stable_sort(im.feat_order.begin(), im.feat_order.end(), [&](int a, int b) {
    return im.feat_cell[static_cast<std::size_t>(a)] < im.feat_cell[static_cast<std::size_t>(b)];
  });
}

FixOutcome FixEstimator::matchByCell(const MatchGrid& grid) const {
  Impl& im = *impl_;
  const int window_landmarks = static_cast<int>(im.cand.size());
  const int nx = grid.nx, ny = grid.ny;
  const std::size_t row_bytes = static_cast<std::size_t>(im.desc.cols) * im.desc.elemSize();
  if (im.win_desc.cols != im.desc.cols || im.win_desc.type() != im.desc.type()) return FixOutcome::kFewMatches;
  im.best_of_landmark.assign(static_cast<std::size_t>(window_landmarks), -1);
  std::vector<cv::DMatch>& good = im.good;
  good.clear();
  good.reserve(im.kps.size());
  im.q_buf.create(std::max(static_cast<int>(im.kps.size()), 1), im.desc.cols, im.desc.type());
  im.t_buf.create(std::max(window_landmarks, 1), im.desc.cols, im.desc.type());
  for (std::size_t a = 0; a < im.feat_order.size();) {
    const int c = im.feat_cell[static_cast<std::size_t>(im.feat_order[a])];
    std::size_t b = a;
    while (b < im.feat_order.size() && im.feat_cell[static_cast<std::size_t>(im.feat_order[b])] == c) ++b;
    const int cx = c / ny, cy = c % ny;
    im.train_map.clear();
    for (int ix = std::max(cx - 1, 0); ix <= std::min(cx + 1, nx - 1); ++ix)
      for (int iy = std::max(cy - 1, 0); iy <= std::min(cy + 1, ny - 1); ++iy) {
        const std::size_t cc = static_cast<std::size_t>(ix * ny + iy);
        for (int k = im.cell_start[cc]; k < im.cell_start[cc + 1]; ++k)
          im.train_map.push_back(im.cell_items[static_cast<std::size_t>(k)]);
      }
    if (!im.train_map.empty()) {
      const int nq = static_cast<int>(b - a), nt = static_cast<int>(im.train_map.size());
      for (int k = 0; k < nq; ++k)
        std::memcpy(im.q_buf.ptr(k), im.desc.ptr(im.feat_order[a + static_cast<std::size_t>(k)]), row_bytes);
      for (int k = 0; k < nt; ++k)
        std::memcpy(im.t_buf.ptr(k), im.win_desc.ptr(im.train_map[static_cast<std::size_t>(k)]), row_bytes);
      im.knn.clear();  // knnMatch appends
      im.matcher->knnMatch(im.q_buf.rowRange(0, nq), im.t_buf.rowRange(0, nt), im.knn, 2);
      for (const auto& m : im.knn) {
        if (m.empty()) continue;
        if (m.size() >= 2 && !(m[0].distance < static_cast<float>(o_.ratio) * m[1].distance)) continue;
        cv::DMatch g = m[0];
        g.queryIdx = im.feat_order[a + static_cast<std::size_t>(g.queryIdx)];
        g.trainIdx = im.train_map[static_cast<std::size_t>(g.trainIdx)];
        good.push_back(g);
      }
    }
    a = b;
  }
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::oneMatchPerLandmark(const PosePrior& prior, const Plan& plan, const TileSet& tiles,
                                             Correspondences& all, FixResult& res) const {
  Impl& im = *impl_;
  const GeoReference& geo = lm_->georef();
  const Intrinsics& K = cam_.intrinsics();
  const std::vector<cv::DMatch>& good = im.good;
  for (int i = 0; i < static_cast<int>(good.size()); ++i) {
    int& b = im.best_of_landmark[static_cast<std::size_t>(good[static_cast<std::size_t>(i)].trainIdx)];
    if (b < 0 || good[static_cast<std::size_t>(i)].distance < good[static_cast<std::size_t>(b)].distance) b = i;
  }
  std::vector<cv::Point3d>& obj = all.obj;
  std::vector<cv::Point2d>& pix = all.pix;
  std::vector<double>& var = all.var;
  const double orb_scale = lm_->detector().kind == DetectorKind::kOrb ? static_cast<double>(lm_->detector().orb_scale)
                                                                      : 1.0;
  const double frame_gsd = plan.depth / K.fx;
  var.reserve(good.size());
  obj.reserve(good.size());
  pix.reserve(good.size());
  for (int i = 0; i < static_cast<int>(good.size()); ++i) {
    const cv::DMatch& m = good[static_cast<std::size_t>(i)];
    if (im.best_of_landmark[static_cast<std::size_t>(m.trainIdx)] != i) continue;
    const Impl::Cand& c = im.cand[static_cast<std::size_t>(m.trainIdx)];
    const Landmark& l = tiles[static_cast<std::size_t>(c.tile)]->landmarks[static_cast<std::size_t>(c.index)];
    const Vec3 X = geo::llaToNed(geo::Lla{l.lat_rad, l.lon_rad, l.h_m}, prior.lla);
    obj.emplace_back(X.x(), X.y(), X.z());
    // Relative variance of the match in frame pixels: keypoints of pyramid
    // level L are located to ~scale^L pixels of that level's image; the
    // landmark's in reference pixels, seen at the frame's ground sample
    // distance (depth / f at the prior).
    const double sf = std::pow(orb_scale, im.kps[static_cast<std::size_t>(m.queryIdx)].octave);
    const double sr = std::pow(orb_scale, l.octave) * geo.gsdAt(l.x, l.y) / frame_gsd;
    var.push_back(sf * sf + sr * sr);
    const cv::Point2f& p = im.kps[static_cast<std::size_t>(m.queryIdx)].pt;
    pix.emplace_back(p.x, p.y);
  }
  res.matches = static_cast<int>(obj.size());
  if (res.matches < std::max(o_.min_matches, 6)) return FixOutcome::kFewMatches;
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::pnpRansac(const Plan& plan, const Correspondences& all, PnpSolution& pnp,
                                   FixResult& res) const {
  Impl& im = *impl_;
  // (6) PnP with RANSAC, world = local NED about the prior [m], seeded with
  // the prior's camera pose (x_c = R x_n + t, R = C_c_n, t = −R c).
  const Mat3 R0 = plan.C_n_c0.transpose();
  const Vec3 t0 = -R0 * plan.c_prior;
  cv::Mat R0cv(3, 3, CV_64F);
  cv::Mat& rvec = pnp.rvec;
  cv::Mat& tvec = pnp.tvec;
  tvec = (cv::Mat_<double>(3, 1) << t0.x(), t0.y(), t0.z());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R0cv.at<double>(i, j) = R0(i, j);
  cv::Rodrigues(R0cv, rvec);
  std::vector<int>& inl = pnp.inliers;
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(all.obj, all.pix, im.K, im.D, rvec, tvec, true, o_.ransac_iterations,
                            static_cast<float>(o_.ransac_px), o_.ransac_confidence, inl, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok || !cv::checkRange(rvec) || !cv::checkRange(tvec)) return FixOutcome::kPnpFailed;
  res.inliers = static_cast<int>(inl.size());
  if (res.inliers < std::max(o_.min_inliers, 4)) return FixOutcome::kFewInliers;
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::refineLm(const Correspondences& all, PnpSolution& pnp, Correspondences& in,
                                  FixResult& res) const {
  Impl& im = *impl_;
  // (7) Levenberg-Marquardt on the inliers; reprojection RMS.
  std::vector<cv::Point3d>& obj_in = in.obj;
  std::vector<cv::Point2d>& pix_in = in.pix;
  std::vector<double>& var_in = in.var;
  obj_in.reserve(pnp.inliers.size());
  pix_in.reserve(pnp.inliers.size());
  for (int i : pnp.inliers) {
    obj_in.push_back(all.obj[static_cast<std::size_t>(i)]);
    pix_in.push_back(all.pix[static_cast<std::size_t>(i)]);
    var_in.push_back(all.var[static_cast<std::size_t>(i)]);
  }
  try {
    cv::solvePnPRefineLM(obj_in, pix_in, im.K, im.D, pnp.rvec, pnp.tvec);
  } catch (const cv::Exception&) {
    return FixOutcome::kPnpFailed;
  }
  std::vector<cv::Point2d> proj;
  cv::projectPoints(obj_in, pnp.rvec, pnp.tvec, im.K, im.D, proj);
  double ss = 0.0;
  for (std::size_t i = 0; i < proj.size(); ++i) {
    const cv::Point2d e = proj[i] - pix_in[i];
    ss += e.dot(e);
  }
  res.rms_px = std::sqrt(ss / static_cast<double>(proj.size()));
  if (!(res.rms_px <= o_.max_rms_px)) return FixOutcome::kReprojection;
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::weightedRefinement(const Correspondences& in, const PnpSolution& pnp, std::vector<Vec2>& obs,
                                            Pose& pose) const {
  const Intrinsics& K = cam_.intrinsics();
  // (8) Weighted Gauss-Newton on the inliers from the LM pose, on the
  // undistorted pixel residuals with respect to (δθ, c):
  // C_n_c = exp([δθ×]) Ĉ_n_c, x_c = Ĉ_c_n (I − [δθ×])(X − c), weights 1/var
  // (the relative variance of each match, above). LM treats all matches
  // alike; the coarse-level ones are several times less precise.
  cv::Mat Rcv;
  cv::Rodrigues(pnp.rvec, Rcv);
  Mat3& R = pose.R;
  Vec3& c = pose.c;
  R = toEigen(Rcv);  // C_c_n
  const cv::Mat& tvec = pnp.tvec;
  c = -R.transpose() * Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  obs.resize(in.obj.size());
  for (std::size_t i = 0; i < in.obj.size(); ++i) {
    const Vec2 u = cam_.undistort(Vec2(in.pix[i].x, in.pix[i].y));
    obs[i] = Vec2(K.fx * u.x() + K.cx, K.fy * u.y() + K.cy);
  }
  Eigen::Matrix<double, 6, 6>& H = pose.H;
  double& rr = pose.rr;
  for (int iter = 0; iter < 4; ++iter) {
    H.setZero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    rr = normalEquations(K, in.obj, obs, in.var, 1.0, R, c, H, g);
    if (!std::isfinite(rr)) return FixOutcome::kPnpFailed;
    if (iter == 3) break;  // H and rr at the final pose, for the covariance
    const Eigen::Matrix<double, 6, 1> dx = H.ldlt().solve(g);
    if (!dx.allFinite()) return FixOutcome::kPnpFailed;
    R = R * geo::rotationVectorToDcm(-dx.head<3>());  // C_c_n exp(−[δθ×])
    c += dx.tail<3>();
  }
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::poseCovariance(const Pose& pose, std::size_t n, double& s2, Mat<6, 6>& S) {
  const Eigen::Matrix<double, 6, 6>& H = pose.H;
  // (9) Covariance Σ = s² (Jᵀ W J)⁻¹ with s² = Σ w r² / (2N − 6).
  const double dof = 2.0 * static_cast<double>(n) - 6.0;
  s2 = pose.rr / dof;
  // Jacobi-scaled conditioning check (radians and metres differ by ~10³).
  const Eigen::Matrix<double, 6, 1> sc = H.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, 6, 6> Hn = sc.asDiagonal() * H * sc.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(Hn, Eigen::EigenvaluesOnly);
  if (!(es.eigenvalues()(0) > 1e-9 * es.eigenvalues()(5))) return FixOutcome::kPnpFailed;
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(Hn);
  if (llt.info() != Eigen::Success) return FixOutcome::kPnpFailed;
  S = s2 * (sc.asDiagonal() * llt.solve(Eigen::Matrix<double, 6, 6>::Identity()) * sc.asDiagonal());
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::gatePose(const PosePrior& prior, const Plan& plan, const Pose& pose, const Mat<6, 6>& S,
                                  FixResult& res) const {
  const Mounting& mount = cam_.mounting();
  const Mat3 C_n_c = pose.R.transpose();
  const Mat3 C_n_b = C_n_c * mount.C_b_c.transpose();
  const Vec3 p_b = aircraftPosition(prior, pose.c);
  const Mat3 cov_att = S.topLeftCorner<3, 3>();
  const Mat3 cov_pos = S.bottomRightCorner<3, 3>();
  // (10) Gates against the prior.
  const Vec3 psi = geo::tiltBetween(C_n_b, prior.C_n_b);
  res.tilt_deg = psi.norm() * constants::kRadToDeg;
  const double att_bound = o_.attitude_sigma * std::sqrt(std::max(maxEig3(prior.cov_tilt_rad2 + cov_att), 0.0)) +
                           o_.attitude_floor_deg * constants::kDegToRad;
  if (!(psi.norm() <= att_bound)) return FixOutcome::kAttitude;
  const geo::Lla lla = geo::nedToLla(p_b, prior.lla);
  res.dh_m = lla.h_m - prior.lla.h_m;
  const double alt_bound = o_.altitude_sigma * std::sqrt(std::max(prior.cov_ned_m2(2, 2) + cov_pos(2, 2), 0.0)) +
                           o_.altitude_floor_m;
  if (!(std::abs(res.dh_m) <= alt_bound)) return FixOutcome::kAltitude;
  if (!(p_b.head<2>().norm() <= plan.win.d)) return FixOutcome::kOutsideWindow;
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::gateInlierSpread(const Correspondences& in, FixResult& res) const {
  const Intrinsics& K = cam_.intrinsics();
  // Inliers spread over the image: a fix from one corner of the frame (a
  // strip of land beside water or cloud) pins the pose poorly.
  std::vector<cv::Point2f> in_px(in.pix.begin(), in.pix.end()), hull;
  cv::convexHull(in_px, hull);
  res.inlier_spread = cv::contourArea(hull) / (static_cast<double>(K.width) * static_cast<double>(K.height));
  if (!(res.inlier_spread >= o_.min_inlier_spread)) return FixOutcome::kInlierSpread;
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::attitudeAidedPose(const PosePrior& prior, const Correspondences& in,
                                           const std::vector<Vec2>& obs, double s2, Pose& pose, Vec3& p_fix,
                                           Mat3& cov_fix) const {
  const Mounting& mount = cam_.mounting();
  const Intrinsics& K = cam_.intrinsics();
  Mat3& R = pose.R;
  Vec3& c = pose.c;
  // (10b) Attitude-aided pose. The camera-only solution trades tilt against
  // position (a tilt δθ moves the image like a shift of depth·δθ); the INS
  // knows the attitude far better. The final pose is the maximum a posteriori
  // estimate with the prior camera attitude C_n_b C_b_c as a measurement of
  // δθ with covariance P_ψ + σ_mount² I (information Λ):
  //   minimise Σ w r²/s² + (δθ − r_p)ᵀ Λ (δθ − r_p),  exp([r_p×]) Ĉ_n_c = C_n_c,prior,
  // by Gauss-Newton from the gated camera-only pose; Σ = (JᵀWJ/s² + diag(Λ, 0))⁻¹.
  // The fix then depends on the INS attitude by depth·δψ (a few cm for a
  // navigation-grade tilt), which the filter does not model.
  const double sm = o_.mount_sigma_deg * constants::kDegToRad;
  const Mat3 P_att = 0.5 * (prior.cov_tilt_rad2 + prior.cov_tilt_rad2.transpose()) + sm * sm * Mat3::Identity();
  Eigen::LDLT<Mat3> ldlt_att(P_att);
  if (ldlt_att.info() != Eigen::Success) return FixOutcome::kPnpFailed;
  const Mat3 Lambda = ldlt_att.solve(Mat3::Identity());
  const Mat3 C_prior = prior.C_n_b * mount.C_b_c;
  Eigen::Matrix<double, 6, 6> Hm;
  for (int iter = 0; iter < 4; ++iter) {
    Hm.setZero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    if (!std::isfinite(normalEquations(K, in.obj, obs, in.var, s2, R, c, Hm, g))) return FixOutcome::kPnpFailed;
    const Vec3 r_p = geo::dcmToRotationVector(C_prior * R);  // C_prior (C_n_c)ᵀ, R = C_c_n
    Hm.topLeftCorner<3, 3>() += Lambda;
    g.head<3>() += Lambda * r_p;
    if (iter == 3) break;
    const Eigen::Matrix<double, 6, 1> dx = Hm.ldlt().solve(g);
    if (!dx.allFinite()) return FixOutcome::kPnpFailed;
    R = R * geo::rotationVectorToDcm(-dx.head<3>());
    c += dx.tail<3>();
  }
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ld(Hm);
  if (ld.info() != Eigen::Success) return FixOutcome::kPnpFailed;
  const Eigen::Matrix<double, 6, 6> Sm = ld.solve(Eigen::Matrix<double, 6, 6>::Identity());
  if (!Sm.allFinite()) return FixOutcome::kPnpFailed;
  p_fix = aircraftPosition(prior, c);
  cov_fix = Sm.bottomRightCorner<3, 3>();
  return FixOutcome::kAccepted;
}

FixOutcome FixEstimator::gateGeometry(const Mat3& cov_fix) const {
  const double fix_sigma_h = std::sqrt(std::max(maxEig2(cov_fix.topLeftCorner<2, 2>()), 0.0));
  if (!(fix_sigma_h <= o_.max_fix_sigma_m)) return FixOutcome::kWeakGeometry;
  return FixOutcome::kAccepted;
}

void FixEstimator::writeFix(const PosePrior& prior, Time exposure, const Vec3& p_fix, const Mat3& cov_fix,
                            FixResult& res) const {
  const geo::Lla lla_fix = geo::nedToLla(p_fix, prior.lla);
  // (11) The fix.
  res.fix.t = exposure;
  res.fix.lat_rad = lla_fix.lat_rad;
  res.fix.lon_rad = lla_fix.lon_rad;
  res.fix.h_m = lla_fix.h_m;
  res.fix.cov_ned_m2 = 0.5 * (cov_fix + cov_fix.transpose()) + o_.georef_sigma_m * o_.georef_sigma_m * Mat3::Identity();
  res.fix.has_height = true;
  res.fix.source = 2;
}

Vec3 FixEstimator::aircraftPosition(const PosePrior& prior, const Vec3& c) const {
  return c - prior.C_n_b * cam_.mounting().l_b_c;  // lever arm through the prior attitude
}

}  // namespace magvis::vision
