#pragma once
// χ² distribution helpers for consistency checks and gates.
namespace magvis {

/// Regularized lower incomplete gamma function P(a, x) (series for x < a + 1,
/// continued fraction otherwise; Press et al., Numerical Recipes §6.2).
double regularizedGammaP(double a, double x);

/// Quantile of χ²(dof) at probability p ∈ (0, 1): the x with P(dof/2, x/2) = p,
/// by bisection (relative accuracy 1e-12). NaN outside the domain.
double chiSquareQuantile(double dof, double p);

}  // namespace magvis
