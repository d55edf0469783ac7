#include "magvis/io/flight_file.hpp"

#include <cmath>
#include <cstdio>

#include "magvis/core/constants.hpp"
#include "magvis/io/flat_flight.hpp"

namespace magvis::io {

namespace c = magvis::constants;

namespace {

H5Array array1(const std::vector<double>& v) { return H5Array{{v.size()}, v}; }

}  // namespace

Result<void> writeFlightMap(H5File& f, const mag::Map& map, const std::string& source) {
  const mag::MapGrid& g = map.grid();
  std::vector<double> xx(static_cast<std::size_t>(g.nx)), yy(static_cast<std::size_t>(g.ny));
  for (int j = 0; j < g.nx; ++j) xx[static_cast<std::size_t>(j)] = (g.lon0_rad + j * g.dlon_rad) * c::kRadToDeg;
  for (int i = 0; i < g.ny; ++i) yy[static_cast<std::size_t>(i)] = (g.lat0_rad + i * g.dlat_rad) * c::kRadToDeg;
  if (auto r = f.write("/map/map",
                       H5Array{{static_cast<std::size_t>(g.ny), static_cast<std::size_t>(g.nx)}, g.values_nT});
      !r)
    return r;
  if (auto r = f.write("/map/xx", array1(xx)); !r) return r;
  if (auto r = f.write("/map/yy", array1(yy)); !r) return r;
  if (auto r = f.write("/map/alt", H5Array{{}, {g.alt_m}}); !r) return r;
  if (!g.mask.empty()) {
    std::vector<double> m(g.mask.begin(), g.mask.end());
    if (auto r = f.write("/map/mask", H5Array{{static_cast<std::size_t>(g.ny), static_cast<std::size_t>(g.nx)}, m}); !r)
      return r;
  }
  if (!g.sigma_nT.empty())
    if (auto r = f.write("/map/std",
                         H5Array{{static_cast<std::size_t>(g.ny), static_cast<std::size_t>(g.nx)}, g.sigma_nT});
        !r)
      return r;
  return f.writeStringAttribute("/map", "source", source);
}

Result<FlatColumns> readMagnetometerColumns(const std::string& path, const std::string& flux,
                                            const std::string& scalar) {
  const std::vector<std::string> names{flux + "_x", flux + "_y", flux + "_z", scalar};
  auto f = H5File::open(path);
  if (!f) return f.error();
  auto fmt = f->readStringAttribute("/", "format");
  if (!fmt || *fmt != kFlightFormat) return readFlatColumns(path, names);
  auto v = f->read("/vector_mag");
  auto s = f->read("/scalar_mag");
  if (!v) return v.error();
  if (!s) return s.error();
  if (v->dims.size() != 2 || v->dims[1] < 4 || s->dims.size() != 2 || s->dims[1] < 2 || v->dims[0] != s->dims[0])
    return Error{path + ": /vector_mag and /scalar_mag do not have the magvis-flight layout"};
  const auto n = static_cast<Eigen::Index>(v->dims[0]);
  const std::size_t vc = v->dims[1], sc = s->dims[1];
  FlatColumns out;
  out.path = path;
  out.tt.resize(n);
  VecX x(n), y(n), z(n), m(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto r = static_cast<std::size_t>(i);
    out.tt[i] = v->data[r * vc];
    if (s->data[r * sc] != out.tt[i])
      return Error{path + ": /vector_mag and /scalar_mag times differ at row " + std::to_string(i)};
    x[i] = v->data[r * vc + 1];
    y[i] = v->data[r * vc + 2];
    z[i] = v->data[r * vc + 3];
    m[i] = s->data[r * sc + 1];
  }
  out.columns = {{names[0], x}, {names[1], y}, {names[2], z}, {names[3], m}};
  return out;
}

Result<bool> hasHeightValue(const std::string& where, std::size_t row, double v) {
  if (v != 0.0 && v != 1.0) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return Error{where + " row " + std::to_string(row) + " is " + buf + ", not 0 or 1"};
  }
  return v == 1.0;
}

}  // namespace magvis::io
