#pragma once
// Filter configuration files (`magvis run --config filter.yaml`): the
// navigator's options, every key optional (defaults: engine::NavigatorOptions),
// unknown keys, wrong types and out-of-range values reported together with the
// file and key (docs/file-formats.md, "Filter configuration").
//
//   filter:
//     imu_grade: navigation          # consumer, tactical, navigation, perfect
//     init_pos_sigma_m: 3.0
//     init_vel_sigma_m_s: 0.05
//     init_tilt_sigma_rad: 1.0e-4
//     init_heading_sigma_rad: 1.0e-3
//     mag_bias_sigma_nT: 10.0
//     mag_bias_tau_s: 600.0
//     mag_noise_nT: 0.4
//     baro_bias_sigma_m: 5.0
//     baro_bias_tau_s: 1800.0
//     baro_noise_m: 1.0
//     gate_probability: 0.999        # 0: no gate
//     covariance_propagation: accumulated   # or every_imu
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/engine/navigator.hpp"

namespace magvis::io {

/// Applies the `filter` section of `path` to `o` (keys absent keep their value).
Result<void> readFilterConfig(const std::string& path, engine::NavigatorOptions& o);

}  // namespace magvis::io
