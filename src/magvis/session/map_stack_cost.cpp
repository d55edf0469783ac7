#include "magvis/session/map_stack_cost.hpp"

#include <algorithm>
#include <cmath>

#include "magvis/io/flight_reader.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

bool MapStackCost::withinBudget() const { return cells <= kMapStackMaxCells && peak_bytes <= kMapStackMaxBytes; }

MapStackCost mapStackCost(const mag::Map& map, double max_alt_m, const mag::ContinuationOptions& o) {
  const mag::MapGrid& g = map.grid();
  MapStackCost c;
  // Levels alt, alt + 100, ... below max_alt + 200 (at least two).
  const double span = std::max(max_alt_m, g.alt_m) + 200.0 - g.alt_m;
  c.levels = std::max(2.0, std::ceil(span / 100.0));
  if (!std::isfinite(c.levels)) c.levels = HUGE_VAL;
  // Level k (Δz = 100 k m) is transformed on (nx + bx k) x (ny + by k) cells;
  // the base level (k = 0) is not transformed. Σ over k = 1..m in closed form.
  const double nx = g.nx, ny = g.ny;
  const double m = c.levels - 1.0;
  // Σ over the levels of one continuation each with padding factor `pad`.
  auto work = [&](double pad, double& big_nx, double& big_ny) {
    const double bx = 2.0 * pad * 100.0 / map.dxMetres(), by = 2.0 * pad * 100.0 / map.dyMetres();
    big_nx = nx + bx * m;
    big_ny = ny + by * m;
    return m * nx * ny + (nx * by + ny * bx) * m * (m + 1.0) / 2.0 + bx * by * m * (m + 1.0) * (2.0 * m + 1.0) / 6.0;
  };
  const double pad = o.pad ? o.pad_factor : 0.0;
  const double once = work(pad, c.largest_nx, c.largest_ny);
  double unused_nx = 0.0, unused_ny = 0.0;
  const double other = work(o.pad ? 0.1 * o.pad_factor : 1.0, unused_nx, unused_ny);
  // Each level is continued twice, its value and its vertical derivative
  // (mag/map_stack.hpp), once more with a narrower padding for its
  // continuation 1σ, and the base level's derivative once more (on the grid
  // itself, to the padding's few cells).
  c.cells = 2.0 * once + other + nx * ny;
  // The padded real grid and its half spectrum (complex), and every level,
  // its derivative and its continuation 1σ (with a mask byte) kept.
  c.peak_bytes = 16.0 * c.largest_nx * c.largest_ny + 41.0 * c.levels * nx * ny;
  c.seconds = c.cells / kMapStackCellsPerSecond;
  return c;
}

double highestAltitudeWithinBudget(const mag::Map& map, const mag::ContinuationOptions& o) {
  double lo = map.grid().alt_m, hi = lo + 1e6;
  if (!mapStackCost(map, lo, o).withinBudget()) return lo;
  for (int k = 0; k < 60; ++k) {
    const double mid = 0.5 * (lo + hi);
    (mapStackCost(map, mid, o).withinBudget() ? lo : hi) = mid;
  }
  return std::floor(lo / 100.0) * 100.0;
}

std::string text(const MapStackCost& c) {
  return format("%.6g levels, padded grids up to %.6g x %.6g cells, %.2g cells of FFT work (about %.2g s), %.2g MB",
                c.levels, std::ceil(c.largest_nx), std::ceil(c.largest_ny), c.cells, c.seconds, c.peak_bytes / 1e6);
}

Result<MapStackCost> checkMapStackCost(const mag::Map& map, double max_alt_m, const std::string& what) {
  const MapStackCost c = mapStackCost(map, max_alt_m);
  if (c.withinBudget()) return c;
  const mag::MapGrid& g = map.grid();
  return Error{format("%s: the map stack (%d x %d cells of %.0f x %.0f m at %.0f m, continued to 200 m above it in "
                      "100 m levels) would be %s; the budget is %.2g cells (about %.0f s) and %.0f GiB: the highest "
                      "height within it is %.0f m",
                      what.c_str(), g.nx, g.ny, map.dxMetres(), map.dyMetres(), g.alt_m, text(c).c_str(),
                      kMapStackMaxCells, kMapStackMaxCells / kMapStackCellsPerSecond,
                      kMapStackMaxBytes / (1024.0 * 1024 * 1024), highestAltitudeWithinBudget(map))};
}

Result<mag::Map> readMapOrFlightMap(const std::string& path) { return io::readMap(path); }

}  // namespace magvis::session
