#pragma once
// The 15-state INS error vector (Pinson model) — documented once here.
//
//  idx  block      meaning                                  units
//  0-2  kPos       δp: position error north, east, down      m
//  3-5  kVel       δv: velocity error north, east, down      m/s
//  6-8  kAtt       ψ:  attitude tilt error, NED axes         rad
//  9-11 kAccBias   δb_a: accelerometer bias error, body      m/s²
// 12-14 kGyroBias  δb_g: gyro bias error, body               rad/s
//
// Sign: truth = estimate + error, for every state.
//   p = p̂ + δp   (δp_N = (R_N+h) δL, δp_E = (R_E+h) cos L δλ, δp_D = -δh)
//   v = v̂ + δv,  b = b̂ + δb
//   C_n_b = exp([ψ×]) Ĉ_n_b   (small angle: Ĉ = (I - [ψ×]) C, the tilt of
//   Titterton & Weston 2004 eq. 10.10; geo::applyTilt / geo::removeTilt)
// Injection of an estimated error δx̂ (closed loop): p̂ += δp̂, v̂ += δv̂,
// Ĉ ← exp([ψ̂×]) Ĉ, b̂ += δb̂, then δx̂ ← 0.
#include "magvis/core/state_block.hpp"

namespace magvis::ins::es {

constexpr Block kPos{0, 3};
constexpr Block kVel{3, 3};
constexpr Block kAtt{6, 3};
constexpr Block kAccBias{9, 3};
constexpr Block kGyroBias{12, 3};
constexpr int kDim = 15;

/// Process-noise inputs w of the Pinson model (G maps them into the state).
constexpr Block kNoiseAccel{0, 3};     ///< accelerometer white noise [m/s²/√Hz]
constexpr Block kNoiseGyro{3, 3};      ///< gyro white noise [rad/s/√Hz]
constexpr Block kNoiseAccBias{6, 3};   ///< accelerometer bias FOGM driving noise
constexpr Block kNoiseGyroBias{9, 3};  ///< gyro bias FOGM driving noise
constexpr int kNoiseDim = 12;

}  // namespace magvis::ins::es
