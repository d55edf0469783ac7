#pragma once
// The accuracy of a navigation run against its truth, epoch by epoch: the
// horizontal error (DRMS, CEP, max, final: metrics.hpp) and the NEES of the
// estimate's covariance; the NIS of the magnetometer updates is gathered
// beside them.
#include "magvis/core/eigen.hpp"
#include "magvis/eval/metrics.hpp"
#include "magvis/ins/strapdown.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::eval {

/// The navigation state of a truth sample.
ins::NavState truthState(const TruthSample& t);

struct RunEvaluation {
  /// NEES over 9 states (position, velocity, tilt) or 2 (horizontal position,
  /// when the truth has no velocity and attitude).
  explicit RunEvaluation(int nees_dof = 9) : nees(nees_dof) {}
  HorizontalErrors errors;
  ChiSquareMean nees;
  ChiSquareMean nis{1};           ///< magnetometer updates that reached the filter (gated ones too)
  ChiSquareMean nis_accepted{1};  ///< those the χ² gate let through
  /// Adds the error of `estimate` against `truth` and its NEES with the
  /// covariance P of δp, δv, ψ (ins/error_state.hpp order); returns the NEES.
  double add(const TruthSample& truth, const ins::NavState& estimate, const Mat<9, 9>& P);
};

}  // namespace magvis::eval
