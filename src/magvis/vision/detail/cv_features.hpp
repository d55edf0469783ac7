#pragma once
// Private to the vision module's .cpp files (never included by a public
// header): the OpenCV detector factory shared by the landmark tiles and the
// fix estimator, so reference and frame features are made the same way.
#include <opencv2/features2d.hpp>

#include "magvis/vision/landmarks.hpp"

namespace magvis::vision::detail {

constexpr int kOrbEdgeThreshold = 31;  ///< [pixels of each pyramid level]
constexpr int kOrbPatchSize = 31;      ///< [pixels]

/// OpenCV on the calling thread's CPU only, called before any OpenCV work on a
/// thread: no hidden thread pool (TBB in Debian's build) competing with the
/// real-time path — the vision module's parallelism is its own FixWorker — and
/// no OpenCL offload (whose runtime differs from machine to machine), so a
/// frame's processing time is that of one core and results do not depend on
/// the machine's GPU.
void cpuOnly();

/// A detector/descriptor of kind o.kind keeping at most n features.
cv::Ptr<cv::Feature2D> makeFeature2D(const DetectorOptions& o, int n);

/// Detects and describes `img` (only where `mask` is nonzero when given) and
/// keeps at most n keypoints (AKAZE has no limit of its own: the strongest n).
void detectAndDescribe(cv::Feature2D& f, DetectorKind kind, const cv::Mat& img, const cv::Mat& mask, int n,
                       std::vector<cv::KeyPoint>& kps, cv::Mat& desc);

}  // namespace magvis::vision::detail
