#pragma once
// In-flight Tolles-Lawson calibration: the magnetometer samples of a
// calibration segment are collected as they arrive, with the navigator's
// position at each; when the segment ends the coefficients are fitted
// (mag::fitTollesLawson) and the level of the compensated signal is fixed
// against the map.
//
// Why the level: two combinations of the 18 coefficients are invisible in the
// band-passed fit (mag::tlStructuralNullDirections); they leave a near-constant
// offset of the compensated scalar, of any size (tens to hundreds of nT). While
// the position is known (GNSS during the calibration), the offset is the median
// of compensated − |main field| − map over the segment; it seeds the filter's
// magnetic bias, which then tracks what remains.
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/mag/tolles_lawson.hpp"

namespace magvis::engine {

struct CalibrationResult {
  mag::TlFit fit;
  double level_offset_nT = 0.0;   ///< median of compensated − main − map over the segment
  std::size_t level_samples = 0;  ///< samples on the map used for it
};

/// The level of a compensated scalar over the map: the median, over the
/// samples whose position is on the map, of compensated − main field −
/// anomaly (the map stack read at each height, clamped to its levels). The
/// band-passed Tolles-Lawson fit cannot see this constant. No sample on the
/// map: offset 0, samples 0.
struct LevelOffset {
  double offset_nT = 0.0;
  std::size_t samples = 0;
};
LevelOffset levelOffset(const VecX& compensated_nT, const std::vector<geo::Lla>& positions, const mag::MainField& field,
                        double year, const mag::MapStack& maps);

class InFlightCalibration {
 public:
  InFlightCalibration(Time t0, Time t1, const mag::TlFitOptions& o) : t0_(t0), t1_(t1), o_(o) {}

  /// A magnetometer pair (fluxgate, raw scalar) and the estimated position then.
  void add(Time t, const Vec3& flux_nT, double scalar_nT, const geo::Lla& p_est);
  /// True once a sample after the segment's end has been seen and finish() not yet called.
  bool due(Time t) const { return !done_ && t > t1_; }
  bool done() const { return done_; }
  Time end() const { return t1_; }
  const mag::TlFitOptions& options() const { return o_; }

  /// Fits the coefficients and the level.
  Result<CalibrationResult> finish(const mag::MainField& field, double year, const mag::MapStack& maps);

 private:
  Time t0_, t1_;
  mag::TlFitOptions o_;
  bool done_ = false;
  std::vector<Vec3> flux_;
  std::vector<double> scalar_;
  std::vector<geo::Lla> p_;
};

}  // namespace magvis::engine
