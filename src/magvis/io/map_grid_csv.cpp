#include "magvis/io/map_grid_csv.hpp"

#include <algorithm>
#include <cmath>
#include "magvis/core/constants.hpp"
#include "magvis/core/partial_file.hpp"

namespace magvis::io {

Result<void> writeMapGridCsv(const std::string& path, const mag::Map& map, int max_per_axis) {
  PartialOfstream f;
  if (auto r = f.open(path); !r) return r;
  const mag::MapGrid& g = map.grid();
  const int si = std::max(1, (g.ny + max_per_axis - 1) / max_per_axis);
  const int sj = std::max(1, (g.nx + max_per_axis - 1) / max_per_axis);
  f.stream().precision(10);
  f << "lat_deg,lon_deg,anomaly_nT\n";
  for (int i = 0; i < g.ny; i += si) {
    for (int j = 0; j < g.nx; j += sj) {
      const std::size_t k = static_cast<std::size_t>(i) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(j);
      const bool valid = g.mask.empty() || g.mask[k];
      f << (g.lat0_rad + i * g.dlat_rad) * constants::kRadToDeg << ','
        << (g.lon0_rad + j * g.dlon_rad) * constants::kRadToDeg << ',';
      if (valid && std::isfinite(map.value(i, j)))
        f << map.value(i, j) << '\n';
      else
        f << "nan\n";
    }
    f << '\n';
  }
  return f.commit();
}

}  // namespace magvis::io
