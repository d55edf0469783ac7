#include "magvis/session/map_tools.hpp"

#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include "magvis/io/map_file.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

namespace {

bool isHdf5Path(const std::string& p) {
  const std::string ext = std::filesystem::path(p).extension().string();
  return ext == ".h5" || ext == ".hdf5";
}

// One HDF5 map continued to another HDF5 file with no Map in between: the
// values are read straight into the FFT buffer, continued there and written
// from it, so that buffer (ContinuationWorkspace) is the only copy of the grid
// in memory. The same result as continueMap on readMap's map. Returns the
// altitude written.
Result<double> continueH5ToH5(const std::string& in, const std::string& out, double dz,
                              const mag::ContinuationOptions& options) {
  std::optional<mag::ContinuationWorkspace> work;
  auto header = io::readMapH5Into(in, [&](const mag::MapGrid& h) -> Result<double*> {
    if (!std::isfinite(h.alt_m)) return Error{in + ": field 'alt' is not finite"};
    const mag::GridSpacing s = mag::spacingMetres(h);
    auto w = mag::ContinuationWorkspace::create(h.ny, h.nx, s.dx_m, s.dy_m, dz, options);
    if (!w) return Error{in + ": " + w.error().message};
    work.emplace(std::move(*w));
    return work->values();
  });
  if (!header) return header.error();
  if (auto c = mag::checkContinuable(*header, work->values()); !c) return Error{in + ": " + c.error().message};
  if (auto r = work->run(); !r) return Error{in + ": " + r.error().message};
  header->alt_m += dz;
  if (auto w = io::writeMapH5(out, *header, work->values()); !w) return w.error();
  return header->alt_m;
}

}  // namespace

Result<void> writeMapFile(const std::string& path, const mag::Map& m) {
  return isHdf5Path(path) ? io::writeMapH5(path, m) : io::writeMapCsv(path, m);
}

std::string levelPath(const std::string& out, double alt_m) {
  std::ostringstream s;
  s << alt_m;
  const std::filesystem::path p(out);
  if (isHdf5Path(out))
    return (p.parent_path() / (p.stem().string() + "_" + s.str() + "m" + p.extension().string())).string();
  return out + "_" + s.str() + "m";
}

Result<std::string> mapInfo(const std::string& path) {
  auto m = io::readMap(path);
  if (!m) return m.error();
  const mag::MapSummary s = m->summary();
  std::string t = format("map        %s\n", path.c_str()) +
                  format("grid       %d rows (lat) x %d columns (lon)\n", s.ny, s.nx) +
                  format("latitude   %.6f .. %.6f deg, step %.6g deg (%.2f m)\n", s.lat_min_deg, s.lat_max_deg,
                         s.dlat_deg, s.dy_m) +
                  format("longitude  %.6f .. %.6f deg, step %.6g deg (%.2f m)\n", s.lon_min_deg, s.lon_max_deg,
                         s.dlon_deg, s.dx_m) +
                  format("extent     %.2f km north x %.2f km east\n", (s.ny - 1) * s.dy_m / 1e3,
                         (s.nx - 1) * s.dx_m / 1e3) +
                  format("altitude   %.2f m (HAE)\n", s.alt_m) +
                  format("values     min %.3f, max %.3f, mean %.3f, rms %.3f nT\n", s.min_nT, s.max_nT, s.mean_nT,
                         s.rms_nT) +
                  format("masked     %.2f %% of cells\n", 100.0 * s.masked_fraction);
  if (!m->grid().info.empty()) t += format("info       %s\n", m->grid().info.c_str());
  return t;
}

Result<std::vector<MapFileWritten>> continueMapFile(const UpwardRequest& r,
                                                    const std::function<void(const MapFileWritten&)>& written) {
  if (!r.dz_m && r.levels_m.empty()) return Error{r.in + ": give dz or the levels to continue to"};
  std::vector<MapFileWritten> out;
  if (r.dz_m && isHdf5Path(r.out) && io::isHdf5MapFile(r.in)) {
    auto alt = continueH5ToH5(r.in, r.out, *r.dz_m, r.options);
    if (!alt) return alt.error();
    out.push_back({r.out, *alt});
    if (written) written(out.back());
    return out;
  }
  auto base = io::readMap(r.in);
  if (!base) return base.error();
  auto write = [&](const std::string& path, const mag::Map& m) -> Result<void> {
    if (auto w = writeMapFile(path, m); !w) return w;
    out.push_back({path, m.grid().alt_m});
    if (written) written(out.back());
    return {};
  };
  if (r.dz_m) {
    auto m = mag::continueMap(*base, *r.dz_m, r.options);
    if (!m) return Error{r.in + ": " + m.error().message};
    if (auto w = write(r.out, *m); !w) return w.error();
    return out;
  }
  std::vector<double> alts = r.levels_m;
  alts.push_back(base->grid().alt_m);
  auto stack = mag::MapStack::build(*base, alts, r.options);
  if (!stack) return Error{r.in + ": " + stack.error().message};
  for (const mag::Map& m : stack->levels()) {
    bool asked = false;
    for (double a : r.levels_m) asked = asked || a == m.grid().alt_m;
    if (!asked) continue;
    if (auto w = write(levelPath(r.out, m.grid().alt_m), m); !w) return w.error();
  }
  return out;
}

std::string text(const MapFileWritten& w) { return format("wrote %s (altitude %.2f m)\n", w.path.c_str(), w.alt_m); }

Result<std::string> synthesizeMapFile(const mag::SyntheticMapOptions& o, const std::string& out) {
  auto m = mag::synthesizeMap(o);
  if (!m) return m.error();
  if (auto w = writeMapFile(out, *m); !w) return w.error();
  const mag::MapSummary s = m->summary();
  return format("wrote %s: %d x %d cells, rms %.1f nT, range %.1f .. %.1f nT\n", out.c_str(), s.ny, s.nx, s.rms_nT,
                s.min_nT, s.max_nT);
}

}  // namespace magvis::session
