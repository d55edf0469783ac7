#pragma once
// The sections of a run configuration (`filter:`, `engine:`, `vision:`,
// `magnetic_model:`) and the field tables more than one reader shares (the
// IMU error model: the scenario's `imu` and the filter's `imu`; the main
// field: the scenario's `main_field` and `magnetic_model`). Keys, units,
// defaults and ranges: docs/file-formats.md, "Run configuration".
//
// Each read*Section applies the keys present in the mapping to the options
// given (absent keys keep their value) and reports every problem to the
// Reader; each write*Section writes every key, so that reading it back gives
// the same options.
#include <ostream>
#include <string>

#include "magvis/config/schema.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/engine/navigator.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/vision/fix_estimator.hpp"

namespace magvis::config {

struct RunConfig;  // run_config.hpp

/// A run configuration document (a mapping of the four sections, each
/// optional; other top-level keys are problems) into `c`, over its values.
/// Afterwards c.engine.navigator is c.navigator. Defined in run_config.cpp.
void readRunConfigDocument(Reader& r, const YAML::Node& root, RunConfig& c);

/// ins::ImuErrorModel: every field, in the units of its name.
const Fields<ins::ImuErrorModel>& imuErrorFields();
/// mag::MainFieldOptions: name, dir, allow_dipole.
const Fields<mag::MainFieldOptions>& mainFieldFields();
/// The navigator's options in `filter:` other than `imu_grade` and `imu`.
const Fields<engine::NavigatorOptions>& filterFields();
/// The range of `engine.history_s` [s], also the bound of `magvis serve --history`:
/// the history is allocated up front, sized from it (engine/engine.hpp).
constexpr double kMinHistoryS = 0.0;
constexpr double kMaxHistoryS = 60.0;
/// EngineOptions in `engine:` (history_s, history_entries, max_lead_s, mag_timeout_s, imu_timeout_s).
const Fields<engine::EngineOptions>& engineFields();
/// vision::FixOptions in `vision:` other than `detector`.
const Fields<vision::FixOptions>& visionFields();
/// vision::DetectorOptions in `vision.detector:`.
const Fields<vision::DetectorOptions>& detectorFields();

/// `filter:`: `imu_grade` (a preset, applied first wherever it stands), `imu`
/// (ImuErrorModel fields over it) and filterFields().
void readFilterSection(Reader& r, const YAML::Node& n, const std::string& path, engine::NavigatorOptions& o);
/// `engine:`.
void readEngineSection(Reader& r, const YAML::Node& n, const std::string& path, engine::EngineOptions& o);
/// `vision:` with its `detector:`; then min_agl_m < max_agl_m.
void readVisionSection(Reader& r, const YAML::Node& n, const std::string& path, vision::FixOptions& o);
/// `magnetic_model:` (or a scenario's `main_field:`); then the name must not be empty.
void readMainFieldSection(Reader& r, const YAML::Node& n, const std::string& path, mag::MainFieldOptions& o);

void writeFilterSection(std::ostream& out, const engine::NavigatorOptions& o);
void writeEngineSection(std::ostream& out, const engine::EngineOptions& o);
void writeVisionSection(std::ostream& out, const vision::FixOptions& o);
void writeMainFieldSection(std::ostream& out, const char* name, const mag::MainFieldOptions& o);

}  // namespace magvis::config
