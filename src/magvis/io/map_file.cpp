#include "magvis/io/map_file.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/core/huge_pages.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/io/h5.hpp"

#include <cctype>

namespace magvis::io {

namespace c = magvis::constants;

namespace {

// Fills origin and spacing from a degree axis; checks ascending and uniform.
Result<void> axisFromDegrees(const std::vector<double>& deg, const std::string& where, double* origin_rad,
                             double* step_rad) {
  if (deg.size() < 2) return Error{where + " has " + std::to_string(deg.size()) + " values, needs at least 2"};
  for (std::size_t k = 0; k < deg.size(); ++k)
    if (!std::isfinite(deg[k]))
      return Error{where + ": value " + std::to_string(k) + " is " + std::to_string(deg[k]) + ", not a finite angle"};
  const double step = (deg.back() - deg.front()) / static_cast<double>(deg.size() - 1);
  if (!(step > 0.0))
    return Error{where + " is not ascending (first " + std::to_string(deg.front()) + ", last " +
                 std::to_string(deg.back()) + ")"};
  for (std::size_t k = 0; k < deg.size(); ++k) {
    const double expect = deg.front() + step * static_cast<double>(k);
    if (!(std::abs(deg[k] - expect) <= 1e-6 * step)) {
      return Error{where + " is not uniform: value " + std::to_string(k) + " is " + std::to_string(deg[k]) +
                   ", expected " + std::to_string(expect)};
    }
  }
  *origin_rad = deg.front() * c::kDegToRad;
  *step_rad = step * c::kDegToRad;
  return {};
}

std::vector<double> transpose(const std::vector<double>& a, std::size_t rows, std::size_t cols) {
  std::vector<double> t(a.size());
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) t[j * rows + i] = a[i * cols + j];
  return t;
}

std::vector<double> degreesAxis(double origin_rad, double step_rad, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) v[static_cast<std::size_t>(k)] = (origin_rad + k * step_rad) * c::kRadToDeg;
  return v;
}

// Whether a map array of HDF5 dims `dims` is stored transposed (Julia's nx×ny)
// rather than ny×nx row-major; an error if it fits neither.
Result<bool> transposedInFile(const H5File& f, const std::string& name, const std::vector<std::size_t>& dims,
                              std::size_t ny, std::size_t nx, bool julia_square) {
  const std::string where = f.path() + ": dataset '" + name + "'";
  if (dims.size() != 2) return Error{where + " has rank " + std::to_string(dims.size()) + ", expected 2"};
  const bool row_major_fits = dims[0] == ny && dims[1] == nx;
  const bool julia_fits = dims[0] == nx && dims[1] == ny;
  if (row_major_fits && julia_fits) return julia_square;
  if (row_major_fits) return false;
  if (julia_fits) return true;
  return Error{where + " has dims (" + std::to_string(dims[0]) + ", " + std::to_string(dims[1]) + ") but 'yy' has " +
               std::to_string(ny) + " and 'xx' " + std::to_string(nx) + " values"};
}

// A map array in ny×nx row-major order, whatever its file orientation.
Result<std::vector<double>> orientGrid(const H5File& f, const std::string& name, H5Array a, std::size_t ny,
                                       std::size_t nx, bool julia_square) {
  auto t = transposedInFile(f, name, a.dims, ny, nx, julia_square);
  if (!t) return t.error();
  return *t ? transpose(a.data, nx, ny) : std::move(a.data);
}

}  // namespace

Result<mag::MapGrid> readMapH5Into(const std::string& path, const MapValuesInto& into) {
  auto f = H5File::open(path);
  if (!f) return f.error();
  // The fields at the root, or in the one group that holds `map` (a MATLAB
  // v7.3 file's struct, such as MagNav.jl's map_data).
  std::string prefix;
  if (!f->has("map")) {
    auto names = f->list("/");
    if (names) {
      for (const auto& n : *names) {
        if (f->has(n + "/map")) {
          prefix = n + "/";
          break;
        }
      }
    }
  }
  // Every declared size is checked before anything of that size is read.
  auto map_dims = boundedShape(*f, prefix + "map", 2);
  if (!map_dims) return map_dims.error();
  for (const char* axis : {"xx", "yy"})
    if (auto s = boundedShape(*f, prefix + axis); !s) return s.error();
  for (const char* grid : {"mask", "std"})
    if (f->has(prefix + grid))
      if (auto s = boundedShape(*f, prefix + grid); !s) return s.error();
  auto xx = f->read(prefix + "xx"), yy = f->read(prefix + "yy");
  if (!xx) return xx.error();
  if (!yy) return yy.error();
  if (auto r = mag::checkMapSize(yy->size(), xx->size(), path + ": datasets '" + prefix + "yy' and '" + prefix + "xx'");
      !r)
    return r.error();
  mag::MapGrid g;
  if (auto r = axisFromDegrees(xx->data, path + ": dataset '" + prefix + "xx'", &g.lon0_rad, &g.dlon_rad); !r)
    return r.error();
  if (auto r = axisFromDegrees(yy->data, path + ": dataset '" + prefix + "yy'", &g.lat0_rad, &g.dlat_rad); !r)
    return r.error();
  g.nx = static_cast<int>(xx->size());
  g.ny = static_cast<int>(yy->size());
  // A layout attribute that is there but cannot be read is an error, not
  // Julia's order assumed.
  bool julia_square = true;
  auto has_layout = f->hasAttribute(prefix + "map", "layout");
  if (!has_layout) return has_layout.error();
  if (*has_layout) {
    auto layout = f->readStringAttribute(prefix + "map", "layout");
    if (!layout) return layout.error();
    julia_square = *layout != kRowMajorLayout;
  }
  auto transposed = transposedInFile(*f, prefix + "map", *map_dims, yy->size(), xx->size(), julia_square);
  if (!transposed) return transposed.error();

  auto alt = f->read(prefix + "alt");
  if (!alt) return alt.error();
  if (alt->size() != 1) {
    return Error{path + ": dataset '" + prefix + "alt' has " + std::to_string(alt->size()) +
                 " values; only a constant-altitude map (scalar 'alt') is supported"};
  }
  g.alt_m = alt->data[0];
  if (f->has(prefix + "mask")) {
    auto mask = f->read(prefix + "mask");
    if (!mask) return mask.error();
    auto m = orientGrid(*f, prefix + "mask", std::move(*mask), yy->size(), xx->size(), julia_square);
    if (!m) return m.error();
    auto bits = maskFromValues(*m, xx->size(), path + ": dataset '" + prefix + "mask'");
    if (!bits) return bits.error();
    g.mask = std::move(*bits);
  }
  if (f->has(prefix + "std")) {
    auto sd = f->read(prefix + "std");
    if (!sd) return sd.error();
    auto m = orientGrid(*f, prefix + "std", std::move(*sd), yy->size(), xx->size(), julia_square);
    if (!m) return m.error();
    g.sigma_nT = std::move(*m);
  }
  if (f->has(prefix + "info")) {
    auto info = f->readString(prefix + "info");
    if (!info) return info.error();
    g.info = *info;
  }

  if (auto r = mag::checkMapHeader(g, path); !r) return r.error();
  auto out = into(g);
  if (!out) return out.error();
  const std::size_t n = xx->size() * yy->size();
  if (!*transposed) {
    if (auto r = f->readInto(prefix + "map", *out, n); !r) return r.error();
    return g;
  }
  auto map = f->read(prefix + "map");
  if (!map) return map.error();
  const std::vector<double> t = transpose(map->data, xx->size(), yy->size());
  std::copy(t.begin(), t.end(), *out);
  return g;
}

Result<mag::Map> readMapH5(const std::string& path) {
  std::vector<double> values;
  auto g = readMapH5Into(path, [&](const mag::MapGrid& h) -> Result<double*> {
    const std::size_t n = static_cast<std::size_t>(h.ny) * static_cast<std::size_t>(h.nx);
    values.reserve(n);
    core::adviseHugePages(values.data(), n * sizeof(double));  // before resize first writes it
    values.resize(n);
    return values.data();
  });
  if (!g) return g.error();
  g->values_nT = std::move(values);
  return mag::Map::create(std::move(*g), path);
}

Result<void> writeMapH5(const std::string& path, const mag::Map& map) {
  return writeMapH5(path, map.grid(), map.grid().values_nT.data());
}

Result<void> writeMapH5(const std::string& path, const mag::MapGrid& g, const double* values) {
  auto f = H5File::open(path, H5File::Mode::kTruncate);
  if (!f) return f.error();
  const auto ny = static_cast<std::size_t>(g.ny), nx = static_cast<std::size_t>(g.nx);
  if (auto r = f->write("map", {ny, nx}, values); !r) return r;
  if (auto r = f->writeStringAttribute("map", "layout", kRowMajorLayout); !r) return r;
  if (auto r = f->write("xx", H5Array{{nx}, degreesAxis(g.lon0_rad, g.dlon_rad, g.nx)}); !r) return r;
  if (auto r = f->write("yy", H5Array{{ny}, degreesAxis(g.lat0_rad, g.dlat_rad, g.ny)}); !r) return r;
  if (auto r = f->write("alt", H5Array{{}, {g.alt_m}}); !r) return r;
  if (!g.mask.empty()) {
    if (auto r = f->write("mask", H5Array{{ny, nx}, std::vector<double>(g.mask.begin(), g.mask.end())}); !r) return r;
  }
  if (!g.sigma_nT.empty()) {
    if (auto r = f->write("std", H5Array{{ny, nx}, g.sigma_nT}); !r) return r;
    if (auto r = f->writeStringAttribute("std", "layout", kRowMajorLayout); !r) return r;
  }
  if (!g.info.empty()) {
    if (auto r = f->writeString("info", g.info); !r) return r;
  }
  return {};
}

namespace {

// At most max_values numbers (more: an error before they are held).
Result<std::vector<std::vector<double>>> readCsv(const std::string& path, std::size_t max_values = mag::kMaxMapCells) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open"};
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  std::size_t values = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (lineno == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // a UTF-8 byte order mark
    if (line.empty() || line == "\r") continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    int col = 0;
    while (std::getline(ss, cell, ',')) {
      ++col;
      const char* b = cell.c_str();
      char* e = nullptr;
      const double v = std::strtod(b, &e);
      while (e && (*e == ' ' || *e == '\r')) ++e;
      if (e == b || (e && *e != '\0')) {
        return Error{path + ": line " + std::to_string(lineno) + ", column " + std::to_string(col) + ": '" + cell +
                     "' is not a number"};
      }
      row.push_back(v);
      if (++values > max_values)
        return Error{path + ": line " + std::to_string(lineno) + ": more than " + std::to_string(max_values) +
                     " values, more than the map's axes declare (at most " + std::to_string(mag::kMaxMapCells) +
                     " cells are read)"};
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

Result<std::vector<double>> readCsvVector(const std::string& path) {
  auto rows = readCsv(path);
  if (!rows) return rows.error();
  std::vector<double> v;
  for (const auto& r : *rows) v.insert(v.end(), r.begin(), r.end());
  return v;
}

Result<void> writeCsvRows(const std::string& path, const std::vector<double>& v, std::size_t cols) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{path + ": cannot create"};
  for (std::size_t k = 0; k < v.size(); ++k) {
    std::fprintf(f, "%.17g%s", v[k], (k + 1) % cols == 0 ? "\n" : ",");
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) return Error{path + ": write failed"};
  return {};
}

}  // namespace

Result<mag::Map> readMapCsv(const std::string& folder) {
  const std::filesystem::path d(folder);
  auto xx = readCsvVector((d / "xx.csv").string());
  auto yy = readCsvVector((d / "yy.csv").string());
  auto alt = readCsvVector((d / "alt.csv").string());
  if (!xx) return xx.error();
  if (!yy) return yy.error();
  if (!alt) return alt.error();
  if (auto r = mag::checkMapSize(yy->size(), xx->size(), folder + ": yy.csv and xx.csv"); !r) return r.error();
  // The grids hold no more than the axes declare (+1 row of slack for the message of flatten).
  const std::size_t declared = (yy->size() + 1) * xx->size();
  auto map = readCsv((d / "map.csv").string(), declared);
  if (!map) return map.error();
  mag::MapGrid g;
  if (auto r = axisFromDegrees(*xx, (d / "xx.csv").string(), &g.lon0_rad, &g.dlon_rad); !r) return r.error();
  if (auto r = axisFromDegrees(*yy, (d / "yy.csv").string(), &g.lat0_rad, &g.dlat_rad); !r) return r.error();
  g.nx = static_cast<int>(xx->size());
  g.ny = static_cast<int>(yy->size());
  auto flatten = [&](const std::vector<std::vector<double>>& rows,
                     const std::string& name) -> Result<std::vector<double>> {
    const std::string p = (d / name).string();
    if (rows.size() != yy->size()) {
      return Error{p + ": " + std::to_string(rows.size()) + " rows, but yy.csv has " + std::to_string(yy->size()) +
                   " values"};
    }
    std::vector<double> v;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].size() != xx->size()) {
        return Error{p + ": row " + std::to_string(i + 1) + " has " + std::to_string(rows[i].size()) +
                     " values, but xx.csv has " + std::to_string(xx->size())};
      }
      v.insert(v.end(), rows[i].begin(), rows[i].end());
    }
    return v;
  };
  auto values = flatten(*map, "map.csv");
  if (!values) return values.error();
  g.values_nT = std::move(*values);
  if (alt->size() != 1) {
    return Error{(d / "alt.csv").string() + ": " + std::to_string(alt->size()) +
                 " values; only a constant-altitude map is supported"};
  }
  g.alt_m = (*alt)[0];
  if (std::filesystem::exists(d / "mask.csv")) {
    auto mrows = readCsv((d / "mask.csv").string(), declared);
    if (!mrows) return mrows.error();
    auto m = flatten(*mrows, "mask.csv");
    if (!m) return m.error();
    auto bits = maskFromValues(*m, xx->size(), (d / "mask.csv").string());
    if (!bits) return bits.error();
    g.mask = std::move(*bits);
  }
  if (std::filesystem::exists(d / "std.csv")) {
    auto srows = readCsv((d / "std.csv").string(), declared);
    if (!srows) return srows.error();
    auto m = flatten(*srows, "std.csv");
    if (!m) return m.error();
    g.sigma_nT = std::move(*m);
  }
  return mag::Map::create(std::move(g), folder);
}

Result<void> writeMapCsv(const std::string& folder, const mag::Map& map) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) return Error{folder + ": cannot create folder: " + ec.message()};
  const std::filesystem::path d(folder);
  const mag::MapGrid& g = map.grid();
  const auto nx = static_cast<std::size_t>(g.nx);
  if (auto r = writeCsvRows((d / "map.csv").string(), g.values_nT, nx); !r) return r;
  if (auto r = writeCsvRows((d / "xx.csv").string(), degreesAxis(g.lon0_rad, g.dlon_rad, g.nx), 1); !r) return r;
  if (auto r = writeCsvRows((d / "yy.csv").string(), degreesAxis(g.lat0_rad, g.dlat_rad, g.ny), 1); !r) return r;
  if (auto r = writeCsvRows((d / "alt.csv").string(), {g.alt_m}, 1); !r) return r;
  if (!g.mask.empty()) {
    if (auto r = writeCsvRows((d / "mask.csv").string(), std::vector<double>(g.mask.begin(), g.mask.end()), nx); !r)
      return r;
  }
  if (!g.sigma_nT.empty()) {
    if (auto r = writeCsvRows((d / "std.csv").string(), g.sigma_nT, nx); !r) return r;
  }
  return {};
}

namespace {

enum class MapSource { kCsvFolder, kMat5, kMagnavHdf5, kFlightFile, kGdal };

// How a path is read: a folder is CSV; MATLAB v5 starts with its text header
// (v7.3, version 0x0200, is HDF5); an HDF5 file (signature at 0 or after a
// user block) with a `map` at its root or in one group is MagNav.jl's layout
// (`group` names it); a magvis-flight file (root attribute format) is read for
// its own map (/map), the same for every command that takes a map; anything
// else, a netCDF-4 grid among them, goes to GDAL.
Result<MapSource> mapSourceOf(const std::string& path, std::string* group) {
  if (std::filesystem::is_directory(path)) return MapSource::kCsvFolder;
  char head[128] = {};
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{path + ": cannot open"};
  f.read(head, sizeof head);
  const bool v73 = static_cast<unsigned char>(head[124]) == 0x00 && static_cast<unsigned char>(head[125]) == 0x02;
  if (f.gcount() == sizeof head && std::string(head, 6) == "MATLAB" && !v73) return MapSource::kMat5;
  if (auto h = H5File::open(path)) {
    if (auto fmt = h->readStringAttribute("/", "format"); fmt && *fmt == kFlightFormat) return MapSource::kFlightFile;
    if (h->has("map")) return MapSource::kMagnavHdf5;
    if (auto names = h->list("/"))
      for (const auto& n : *names)
        if (h->has(n + "/map")) {
          if (group) *group = n;
          return MapSource::kMagnavHdf5;
        }
  }
  return MapSource::kGdal;
}

}  // namespace

Result<mag::Map> readMap(const std::string& path, const MapReadOptions& options) {
  auto src = mapSourceOf(path, nullptr);
  if (!src) return src.error();
  switch (*src) {
    case MapSource::kCsvFolder: return readMapCsv(path);
    case MapSource::kMat5: return readMapMat(path);
    case MapSource::kMagnavHdf5: return readMapH5(path);
    case MapSource::kFlightFile: return readFlightMap(path);
    case MapSource::kGdal: return readMapGdal(path, options);
  }
  return Error{path + ": unknown map source"};
}

Result<MapFileInfo> mapFileInfo(const std::string& path) {
  std::string group;
  auto src = mapSourceOf(path, &group);
  if (!src) return src.error();
  MapFileInfo i;
  i.crs = "WGS-84 longitude/latitude (MagNav.jl layout)";
  switch (*src) {
    case MapSource::kCsvFolder: i.format = "CSV folder (MagNav.jl)"; break;
    case MapSource::kMat5: i.format = "MATLAB v5"; break;
    case MapSource::kMagnavHdf5:
      i.format = group.empty() ? "HDF5 (MagNav.jl)" : "HDF5 (MATLAB v7.3, fields in group '" + group + "')";
      break;
    case MapSource::kFlightFile: i.format = "magvis-flight file (its own map, /map)"; break;
    case MapSource::kGdal: return rasterMapInfo(path);
  }
  return i;
}

Result<MapFormat> mapFormatFor(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext.empty()) return MapFormat::kCsvFolder;
  if (ext == ".h5" || ext == ".hdf5") return MapFormat::kHdf5;
  if (ext == ".mat") return MapFormat::kMat5;
  if (ext == ".tif" || ext == ".tiff") return MapFormat::kGeoTiff;
  if (ext == ".nc") return MapFormat::kNetCdf;
  if (ext == ".ers") return MapFormat::kErs;
  if (ext == ".grd") return MapFormat::kSurferGrd;
  return Error{path + ": no map format for the extension '" + ext +
               "' (.h5, .mat, .tif, .nc, .ers, .grd, or none for a CSV folder)"};
}

std::string toString(MapFormat f) {
  switch (f) {
    case MapFormat::kHdf5: return "HDF5 (MagNav.jl)";
    case MapFormat::kCsvFolder: return "CSV folder";
    case MapFormat::kMat5: return "MATLAB v5";
    case MapFormat::kGeoTiff: return "GeoTIFF (MAMMAL)";
    case MapFormat::kNetCdf: return "netCDF";
    case MapFormat::kErs: return "ER Mapper ERS";
    case MapFormat::kSurferGrd: return "Surfer 7 GRD";
  }
  return "?";
}

Result<void> writeMap(const std::string& path, const mag::Map& map, std::vector<std::string>* dropped) {
  auto fmt = mapFormatFor(path);
  if (!fmt) return fmt.error();
  switch (*fmt) {
    case MapFormat::kHdf5: return writeMapH5(path, map);
    case MapFormat::kCsvFolder: return writeMapCsv(path, map);
    case MapFormat::kMat5: return writeMapMat(path, map);
    case MapFormat::kGeoTiff: return writeMapGeoTiff(path, map);
    case MapFormat::kNetCdf: return writeMapRaster(path, "netCDF", map, dropped);
    case MapFormat::kErs: return writeMapRaster(path, "ERS", map, dropped);
    case MapFormat::kSurferGrd: return writeMapRaster(path, "GS7BG", map, dropped);
  }
  return Error{path + ": unknown map format"};
}

bool isHdf5MapFile(const std::string& path) {
  auto src = mapSourceOf(path, nullptr);
  return src && *src == MapSource::kMagnavHdf5;
}

Result<mag::Map> mapFromAxes(MapAxes a, const std::string& where) {
  mag::MapGrid g;
  if (auto r = axisFromDegrees(a.xx_deg, where + ": 'xx'", &g.lon0_rad, &g.dlon_rad); !r) return r.error();
  if (auto r = axisFromDegrees(a.yy_deg, where + ": 'yy'", &g.lat0_rad, &g.dlat_rad); !r) return r.error();
  g.nx = static_cast<int>(a.xx_deg.size());
  g.ny = static_cast<int>(a.yy_deg.size());
  g.alt_m = a.alt_m;
  g.values_nT = std::move(a.values_nT);
  auto bits = maskFromValues(a.mask, a.xx_deg.size(), where + ": 'mask'");
  if (!bits) return bits.error();
  g.mask = std::move(*bits);
  g.sigma_nT = std::move(a.sigma_nT);
  g.info = std::move(a.info);
  return mag::Map::create(std::move(g), where);
}

Result<std::vector<std::uint8_t>> maskFromValues(const std::vector<double>& values, std::size_t nx,
                                                 const std::string& where) {
  std::vector<std::uint8_t> m;
  m.reserve(values.size());
  for (std::size_t k = 0; k < values.size(); ++k) {
    const double v = values[k];
    if (v != 0.0 && v != 1.0) {
      char b[64];
      std::snprintf(b, sizeof b, "%.17g", v);
      const std::size_t cols = nx > 0 ? nx : 1;
      return Error{where + ": the value at row " + std::to_string(k / cols) + ", column " + std::to_string(k % cols) +
                   " is " + b + "; a mask holds 0 (masked) or 1 (valid)"};
    }
    m.push_back(v == 1.0 ? 1 : 0);
  }
  return m;
}

Result<std::vector<std::size_t>> boundedShape(const H5File& f, const std::string& name, std::size_t rank) {
  auto dims = f.shape(name);
  if (!dims) return dims.error();
  const std::string where = f.path() + ": dataset '" + name + "'";
  if (rank > 0 && dims->size() != rank)
    return Error{where + " has rank " + std::to_string(dims->size()) + ", expected " + std::to_string(rank)};
  double cells = 1.0;
  for (std::size_t n : *dims) cells *= static_cast<double>(n);
  if (dims->size() == 2) {
    if (auto r = mag::checkMapSize((*dims)[0], (*dims)[1], where); !r) return r.error();
  } else if (cells > static_cast<double>(mag::kMaxMapCells)) {
    return mag::checkMapSize(1, static_cast<std::uint64_t>(cells), where).error();
  }
  return dims;
}

}  // namespace magvis::io
