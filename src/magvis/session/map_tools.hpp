#pragma once
// Anomaly map tools (`magvis map info | convert | upward | synth | grid`) as library
// calls: describe a map file, convert it, continue one to other altitudes,
// synthesize one. Maps are read from every format io::readMap knows and
// written in the format of the output's extension (io::writeMap: .h5, .mat,
// .tif, .nc, .ers, .grd, or a CSV folder without one). Each returns what it
// did; none prints or exits.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/io/survey_file.hpp"
#include "magvis/mag/continuation.hpp"
#include "magvis/mag/gridding.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/mag/synthetic_map.hpp"

namespace magvis::session {

/// In the format of the path's extension (io::writeMap); `dropped` lists what it cannot hold.
Result<void> writeMapFile(const std::string& path, const mag::Map& m, std::vector<std::string>* dropped = nullptr);
/// The file of one continued level: out.h5 + 500 -> out_500m.h5; folder -> folder_500m.
std::string levelPath(const std::string& out, double alt_m);

/// The map's extent, spacing, altitude, value range, masked share, 1σ range,
/// format, CRS and bands, a line each.
Result<std::string> mapInfo(const std::string& path, const io::MapReadOptions& read = {});

/// Reads `in` and writes it to `out` in the format of its extension; returns
/// the lines to print (what was read, written, resampled and not kept).
Result<std::string> convertMapFile(const std::string& in, const std::string& out, const io::MapReadOptions& read = {},
                                   bool gradients = false);

struct UpwardRequest {
  std::string in, out;
  std::optional<double> dz_m;    ///< one map continued by dz (up > 0) to `out`
  std::vector<double> levels_m;  ///< or these altitudes, each to levelPath(out, alt)
  mag::ContinuationOptions options;
  io::MapReadOptions read;  ///< for a foreign input without CRS or altitude
};

struct MapFileWritten {
  std::string path;
  double alt_m = 0.0;
  std::vector<std::string> dropped;  ///< what the file's format cannot hold
};

/// Continues the map and writes the result(s); `written` is called after each file.
Result<std::vector<MapFileWritten>> continueMapFile(const UpwardRequest& r,
                                                    const std::function<void(const MapFileWritten&)>& written = {});
/// "wrote PATH (altitude A m)"
std::string text(const MapFileWritten& w);

struct GridRequest {
  std::string in, out;         ///< survey lines (io/survey_file.hpp); the map (format by extension)
  io::SurveyReadOptions read;  ///< the field column, missing values
  mag::GridOptions options;
};

/// Reads the survey, levels and grids it (mag/gridding.hpp) and writes the
/// map with its 1σ; returns the lines to print (what was read, the
/// levelling, the errors, what was written and what the format dropped).
Result<std::string> gridMapFile(const GridRequest& r);

/// Synthesizes the map and writes it; returns the line to print.
Result<std::string> synthesizeMapFile(const mag::SyntheticMapOptions& o, const std::string& out);

}  // namespace magvis::session
