#include "magvis/session/map_tools.hpp"

#include <filesystem>
#include <sstream>

#include "magvis/io/map_file.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

Result<void> writeMapFile(const std::string& path, const mag::Map& m, std::vector<std::string>* dropped) {
  return io::writeMap(path, m, dropped);
}

std::string levelPath(const std::string& out, double alt_m) {
  std::ostringstream s;
  s << alt_m;
  const std::filesystem::path p(out);
  if (p.has_extension())
    return (p.parent_path() / (p.stem().string() + "_" + s.str() + "m" + p.extension().string())).string();
  return out + "_" + s.str() + "m";
}

Result<std::string> mapInfo(const std::string& path, const io::MapReadOptions& read) {
  auto fi = io::mapFileInfo(path);
  if (!fi) return fi.error();
  auto m = io::readMap(path, read);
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
                  format("masked     %.2f %% of cells (no-data, NaN or the mask)\n", 100.0 * s.masked_fraction) +
                  (s.has_sigma ? format("1 sigma    %.3f .. %.3f nT, mean %.3f nT (per cell)\n", s.sigma_min_nT,
                                        s.sigma_max_nT, s.sigma_mean_nT)
                               : std::string("1 sigma    none in the file\n")) +
                  format("format     %s\n", fi->format.c_str()) + format("crs        %s\n", fi->crs.c_str());
  for (const auto& b : fi->bands) t += format("band       %s\n", b.c_str());
  if (!m->grid().info.empty()) t += format("info       %s\n", m->grid().info.c_str());
  return t;
}

Result<std::vector<MapFileWritten>> continueMapFile(const UpwardRequest& r,
                                                    const std::function<void(const MapFileWritten&)>& written) {
  if (!r.dz_m && r.levels_m.empty()) return Error{r.in + ": give dz or the levels to continue to"};
  auto base = io::readMap(r.in, r.read);
  if (!base) return base.error();
  std::vector<MapFileWritten> out;
  auto write = [&](const std::string& path, const mag::Map& m) -> Result<void> {
    std::vector<std::string> dropped;
    if (auto w = writeMapFile(path, m, &dropped); !w) return w;
    out.push_back({path, m.grid().alt_m, std::move(dropped)});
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

Result<std::string> convertMapFile(const std::string& in, const std::string& out, const io::MapReadOptions& read,
                                   bool gradients) {
  auto fi = io::mapFileInfo(in);
  if (!fi) return fi.error();
  auto fmt = io::mapFormatFor(out);
  if (!fmt) return fmt.error();
  if (gradients && *fmt != io::MapFormat::kGeoTiff) return Error{out + ": --gradients is for GeoTIFF output (.tif)"};
  auto m = io::readMap(in, read);
  if (!m) return m.error();
  std::vector<std::string> dropped;
  if (*fmt == io::MapFormat::kGeoTiff) {
    if (auto w = io::writeMapGeoTiff(out, *m, gradients); !w) return w.error();
  } else if (auto w = io::writeMap(out, *m, &dropped); !w) {
    return w.error();
  }
  const mag::MapSummary s = m->summary();
  std::string t = format("read  %s: %s, %d x %d cells, %.2f %% masked\n", in.c_str(), fi->format.c_str(), s.ny, s.nx,
                         100.0 * s.masked_fraction) +
                  format("wrote %s: %s\n", out.c_str(), io::toString(*fmt).c_str());
  if (m->grid().info.rfind("resampled", 0) == 0) t += format("note  %s\n", m->grid().info.c_str());
  for (const auto& d : dropped) t += format("not kept in %s: %s\n", io::toString(*fmt).c_str(), d.c_str());
  return t;
}

std::string text(const MapFileWritten& w) {
  std::string t = format("wrote %s (altitude %.2f m)\n", w.path.c_str(), w.alt_m);
  for (const auto& d : w.dropped) t += format("  not kept in that format: %s\n", d.c_str());
  return t;
}

Result<std::string> synthesizeMapFile(const mag::SyntheticMapOptions& o, const std::string& out) {
  auto m = mag::synthesizeMap(o);
  if (!m) return m.error();
  if (auto w = writeMapFile(out, *m); !w) return w.error();
  const mag::MapSummary s = m->summary();
  return format("wrote %s: %d x %d cells, rms %.1f nT, range %.1f .. %.1f nT\n", out.c_str(), s.ny, s.nx, s.rms_nT,
                s.min_nT, s.max_nT);
}

}  // namespace magvis::session
