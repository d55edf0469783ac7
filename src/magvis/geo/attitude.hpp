#pragma once
// Attitude: DCM C_n_b (body forward-right-down -> NED), Hamilton quaternion
// q_n_b, rotation vectors, Euler angles (output only), and the tilt-error
// correction used by the error-state filter.
//
// Euler angles are roll φ, pitch θ, yaw ψ applied yaw, then pitch, then roll
// from NED to body, so C_n_b = Rz(ψ) Ry(θ) Rx(φ) (Titterton & Weston 2004
// §3.6.3, p. 41; Groves 2013 eq. 2.22 transposed).
//
// Tilt convention (see ins/error_state.hpp): the estimate Ĉ of a true C is in
// error by the small tilt ψ when Ĉ = exp(-[ψ×]) C ≈ (I - [ψ×]) C
// (Titterton & Weston 2004 eq. 10.10 and 12.6), i.e. truth = exp([ψ×]) Ĉ.
#include "magvis/core/eigen.hpp"

namespace magvis::geo {

/// Skew-symmetric (cross-product) matrix: skew(a) b = a × b.
Mat3 skew(const Vec3& a);

/// C_n_b from roll, pitch, yaw [rad].
Mat3 eulerToDcm(double roll_rad, double pitch_rad, double yaw_rad);
/// (roll, pitch, yaw) [rad] of C_n_b; yaw in (-π, π]. Singular at pitch ±90°.
Vec3 dcmToEuler(const Mat3& C_n_b);

/// exp([φ×]): the DCM of rotation vector φ [rad] (Rodrigues; Groves eq. 2.36).
Mat3 rotationVectorToDcm(const Vec3& phi);
/// The rotation vector of a DCM (inverse of rotationVectorToDcm, |φ| < π).
Vec3 dcmToRotationVector(const Mat3& C);
/// Quaternion of rotation vector φ [rad], exact for all magnitudes.
Quat rotationVectorToQuat(const Vec3& phi);

/// The DCM in error by tilt ψ: exp(-[ψ×]) C_n_b. Equals MagNav.jl correct_Cnb.
Mat3 applyTilt(const Mat3& C_n_b, const Vec3& psi);
/// Removes a tilt ψ from an estimate: exp([ψ×]) Ĉ_n_b (the filter's attitude feedback).
Mat3 removeTilt(const Mat3& C_hat_n_b, const Vec3& psi);
/// Tilt ψ by which Ĉ is in error relative to C (inverse of applyTilt).
Vec3 tiltBetween(const Mat3& C_hat_n_b, const Mat3& C_n_b);

/// MagNav.jl correct_Cnb reproduced exactly, for comparison with MagNav.jl:
/// B C with B = I - (sin m/m)[ψ×] - ((1-cos m)/m²)[ψ×]², m = |ψ|. The sign of the
/// quadratic term makes B not a rotation (the rotation exp(-[ψ×]) has +); the
/// result differs from applyTilt by ~|ψ|² and is not orthonormal. Use
/// applyTilt in magvis itself.
Mat3 magnavCorrectCnb(const Mat3& C_n_b, const Vec3& psi);

/// Nearest orthonormal matrix (polar decomposition via SVD).
Mat3 orthonormalize(const Mat3& C);

}  // namespace magvis::geo
