#pragma once
// YAML configuration → option structs. Every error names the file and key;
// unknown keys are errors, not ignored.
//
//   magnetic_model:
//     name: wmm2025        # GeographicLib magnetic model name
//     dir: /path/to/magnetic  # optional; else GEOGRAPHICLIB_MAGNETIC_PATH / default
//     allow_dipole: false  # optional; built-in dipole when the model is missing (simulation only)
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/mag/main_field.hpp"

namespace magvis::io {

/// Reads the `magnetic_model` section of a YAML file (defaults where absent).
Result<mag::MainFieldOptions> readMainFieldOptions(const std::string& yaml_path);

}  // namespace magvis::io
