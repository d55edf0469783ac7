#pragma once
// Survey lines in a flat flight file (io/flat_table.hpp: HDF5, CSV or MAT):
// the input of `magvis map grid`. Columns `line` (line number, 1003.01),
// `lat` and `lon` [deg], `alt` [m above the ellipsoid] and one field column
// [nT] (default `mag_1_igrf`, SGL's compensated field with the IGRF and the
// diurnal removed: the anomaly). `tt` [s] is read when present. The
// simulator's surveys are written in the same layout.
#include <cstddef>
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/mag/survey.hpp"

namespace magvis::io {

struct SurveyReadOptions {
  std::string field = "mag_1_igrf";  ///< the field column
  /// Rows with a missing value (NaN, an XYZ dummy) in a column used: an
  /// error naming the first (false), or left out and counted (true).
  bool drop_missing = false;
};

struct SurveyRead {
  mag::SurveyData data;
  std::size_t rows = 0;     ///< rows in the file
  std::size_t dropped = 0;  ///< rows left out for a missing value (drop_missing)
};

/// Errors name the file, the column and the row: a missing column, columns of
/// different lengths, a missing value (without drop_missing), a latitude
/// outside ±90 deg or a longitude outside -180..360 deg.
Result<SurveyRead> readSurvey(const std::string& path, const SurveyReadOptions& o = {});

/// Writes the survey as HDF5 root datasets (line, tt when present, lat, lon
/// [deg], alt, and the field as `field_name`), replacing the file.
Result<void> writeSurvey(const std::string& path, const mag::SurveyData& d,
                         const std::string& field_name = "mag_1_igrf");

}  // namespace magvis::io
