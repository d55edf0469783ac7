#pragma once
// The cost of a run's map stack, estimated before it is built, so that a
// height such as 1e7 m is refused with the estimate instead of computing for
// centuries (`magvis serve --max-alt`), and the anomaly map of a file that is
// a map or a magvis-flight file.
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/mag/continuation.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::session {

/// What building a run's map stack costs (mapStackFor, flight_setup.hpp: 100 m
/// levels from the map's altitude to 200 m above the highest height flown,
/// each continued from the base map by FFT, value and vertical derivative, on a grid padded by
/// pad_factor·Δz/spacing cells on each side). The padded grid grows with the
/// square of the height range, so a height such as 1e7 m is years of work;
/// this estimate (closed form, any height) lets a caller refuse it first.
struct MapStackCost {
  double levels = 0.0;      ///< levels of the stack
  double largest_nx = 0.0;  ///< the padded grid of the highest level [cells]
  double largest_ny = 0.0;
  double cells = 0.0;       ///< padded cells transformed, summed over the levels and their derivatives
  double peak_bytes = 0.0;  ///< the largest padded grid and its spectrum, plus the levels kept
  double seconds = 0.0;     ///< at kMapStackCellsPerSecond
  bool withinBudget() const;
};
/// The rate measured on the 2-core development machine (a 301 x 301 map of
/// 100 m continued to 3400 m, 32 levels: 1.2e7 cells in 2.4 s).
constexpr double kMapStackCellsPerSecond = 5e6;
/// The most a run's map stack may cost: about 100 s of continuation there,
/// and memory.
constexpr double kMapStackMaxCells = 5e8;
constexpr double kMapStackMaxBytes = 4.0 * 1024 * 1024 * 1024;

/// The cost of the stack of `map` up to `max_alt_m` (below the map's altitude: the map's).
MapStackCost mapStackCost(const mag::Map& map, double max_alt_m, const mag::ContinuationOptions& o = {});
/// The highest max_alt_m whose stack is within the budget (the map's altitude if none is).
double highestAltitudeWithinBudget(const mag::Map& map, const mag::ContinuationOptions& o = {});
/// "33 levels, padded grids up to 1221 x 1221 cells, 1.2e+07 cells of FFT work (about 2.4 s), 48 MB"
std::string text(const MapStackCost& c);
/// The stack's cost, or an Error when it is beyond the budget: `what` (e.g.
/// "--max-alt 1e+07 m") with the estimate and the highest height within it.
Result<MapStackCost> checkMapStackCost(const mag::Map& map, double max_alt_m, const std::string& what);

/// An anomaly map file, a magvis-flight file's own map (/map) among them: io::readMap.
Result<mag::Map> readMapOrFlightMap(const std::string& path);

}  // namespace magvis::session
