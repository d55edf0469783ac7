#include "magvis/session/map_tools.hpp"

#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include "magvis/io/h5.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

namespace {

// A continued map has no per-cell 1σ: the continuation of the map's errors is
// not modelled.
constexpr const char* kSigmaNotContinued = "the per-cell 1σ (upward continuation does not carry it)";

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
  header->sigma_nT.clear();  // not carried (kSigmaNotContinued)
  if (auto w = io::writeMapH5(out, *header, work->values()); !w) return w.error();
  return header->alt_m;
}

}  // namespace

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
  std::vector<MapFileWritten> out;
  if (r.dz_m && isHdf5Path(r.out) && io::isHdf5MapFile(r.in)) {
    auto alt = continueH5ToH5(r.in, r.out, *r.dz_m, r.options);
    if (!alt) return alt.error();
    out.push_back({r.out, *alt, {}});
    if (io::isHdf5MapFile(r.in)) {
      auto f = io::H5File::open(r.in);
      if (f && (f->has("std") || f->has("map_data/std"))) out.back().dropped.push_back(kSigmaNotContinued);
    }
    if (written) written(out.back());
    return out;
  }
  auto base = io::readMap(r.in, r.read);
  if (!base) return base.error();
  auto write = [&](const std::string& path, const mag::Map& m) -> Result<void> {
    std::vector<std::string> dropped;
    if (base->hasSigma()) dropped.push_back(kSigmaNotContinued);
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
  auto stack = mag::MapStack::build(*base, alts, r.options, /*vertical_derivatives=*/false, /*error_terms=*/false);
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

Result<std::string> gridMapFile(const GridRequest& r) {
  auto sv = io::readSurvey(r.in, r.read);
  if (!sv) return sv.error();
  auto g = mag::gridSurvey(sv->data, r.options);
  if (!g) return Error{r.in + ": " + g.error().message};
  std::vector<std::string> dropped;
  if (auto w = writeMapFile(r.out, g->map, &dropped); !w) return w.error();
  std::string t = format("read %s: %zu rows, field '%s'", r.in.c_str(), sv->rows, r.read.field.c_str());
  if (sv->dropped) t += format(", %zu rows with a missing value left out", sv->dropped);
  t += "\n" + mag::text(g->report);
  const mag::MapSummary s = g->map.summary();
  t += format(
      "wrote %s: %d x %d cells of %.2f m north, %.2f m east at %.1f m, 1 sigma %.2f .. %.2f nT (mean %.2f nT)\n",
      r.out.c_str(), s.ny, s.nx, s.dy_m, s.dx_m, s.alt_m, s.sigma_min_nT, s.sigma_max_nT, s.sigma_mean_nT);
  for (const std::string& d : dropped) t += "not written (the format cannot hold it): " + d + "\n";
  return t;
}

}  // namespace magvis::session
