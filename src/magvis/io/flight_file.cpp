#include "magvis/io/flight_file.hpp"

#include <algorithm>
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

Result<std::optional<BaseStationRecord>> readBaseStation(const std::string& path) {
  auto f = H5File::open(path);
  if (!f) return f.error();
  if (!f->has(kBaseStation)) return std::optional<BaseStationRecord>{};
  auto a = f->read(kBaseStation);
  if (!a) return a.error();
  const std::string where = path + ": " + kBaseStation;
  if (a->dims.size() != 2 || a->dims[1] < 2)
    return Error{where + ": expected rows of t_s, value_nT (a 2-D dataset of at least 2 columns)"};
  const std::size_t n = a->dims[0], c = a->dims[1];
  if (n < 2) return Error{where + ": " + std::to_string(n) + " reading(s); at least 2 are needed to interpolate"};
  BaseStationRecord r;
  r.t_s.resize(n);
  r.value_nT.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s[i] = a->data[i * c];
    r.value_nT[i] = a->data[i * c + 1];
    if (!std::isfinite(r.t_s[i]))
      return Error{where + ": row " + std::to_string(i) + ", t_s = " + std::to_string(r.t_s[i]) + ": not finite"};
    if (!std::isfinite(r.value_nT[i]))
      return Error{where + ": row " + std::to_string(i) + ", value_nT = " + std::to_string(r.value_nT[i]) +
                   ": not finite"};
    if (i > 0 && !(r.t_s[i] > r.t_s[i - 1]))
      return Error{where + ": row " + std::to_string(i) + ", t_s = " + std::to_string(r.t_s[i]) +
                   " is not after the row before (" + std::to_string(r.t_s[i - 1]) + ")"};
  }
  std::vector<double> v = r.value_nT;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
  r.datum_nT = v[n / 2];
  std::vector<double> dt(n - 1);
  for (std::size_t i = 1; i < n; ++i) dt[i - 1] = r.t_s[i] - r.t_s[i - 1];
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  r.period_s = dt[dt.size() / 2];
  return std::optional<BaseStationRecord>(std::move(r));
}

std::optional<double> baseStationVariation(const BaseStationRecord& r, double t, double max_gap_s) {
  if (r.t_s.size() < 2 || !std::isfinite(t)) return std::nullopt;
  if (t < r.t_s.front() || t > r.t_s.back()) {
    const bool before = t < r.t_s.front();
    if (std::abs(t - (before ? r.t_s.front() : r.t_s.back())) > r.period_s) return std::nullopt;
    return (before ? r.value_nT.front() : r.value_nT.back()) - r.datum_nT;
  }
  const auto it = std::upper_bound(r.t_s.begin(), r.t_s.end(), t);
  const std::size_t j = it == r.t_s.end() ? r.t_s.size() - 1 : static_cast<std::size_t>(it - r.t_s.begin());
  const std::size_t i = j - 1;
  const double span = r.t_s[j] - r.t_s[i];
  if (span > max_gap_s) return std::nullopt;
  const double f = (t - r.t_s[i]) / span;
  return r.value_nT[i] + f * (r.value_nT[j] - r.value_nT[i]) - r.datum_nT;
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
