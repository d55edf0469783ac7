#include "magvis/io/survey_file.hpp"

#include <cmath>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/io/flat_table.hpp"

namespace magvis::io {

namespace c = magvis::constants;

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

Result<SurveyRead> readSurvey(const std::string& path, const SurveyReadOptions& o) {
  auto t = FlatTable::open(path);
  if (!t) return t.error();
  const std::string word = columnWord(t->format());
  const std::vector<std::string> names{"line", "lat", "lon", "alt", o.field};
  std::vector<VecX> cols;
  for (const std::string& n : names) {
    if (!t->has(n))
      return Error{path + ": no " + word + " '" + n + "'" +
                   (n == o.field ? " (the field to grid; choose another with --field)" : "") +
                   ": a survey needs line, lat, lon, alt and a field"};
    auto v = t->column(n);
    if (!v) return v.error();
    cols.push_back(std::move(*v));
  }
  for (std::size_t k = 1; k < cols.size(); ++k)
    if (cols[k].size() != cols[0].size())
      return Error{path + ": " + word + " '" + names[k] + "' has " + std::to_string(cols[k].size()) + " rows, 'line' " +
                   std::to_string(cols[0].size())};
  VecX tt;
  if (t->has("tt")) {
    auto v = t->column("tt");
    if (!v) return v.error();
    if (v->size() != cols[0].size())
      return Error{path + ": " + word + " 'tt' has " + std::to_string(v->size()) + " rows, 'line' " +
                   std::to_string(cols[0].size())};
    tt = std::move(*v);
  }
  SurveyRead r;
  r.rows = static_cast<std::size_t>(cols[0].size());
  mag::SurveyData& d = r.data;
  for (std::size_t i = 0; i < r.rows; ++i) {
    const Eigen::Index q = static_cast<Eigen::Index>(i);
    bool missing = false;
    for (std::size_t k = 0; k < cols.size() && !missing; ++k) {
      if (std::isfinite(cols[k][q])) continue;
      if (!o.drop_missing)
        return Error{path + ": row " + std::to_string(i) + ": " + word + " '" + names[k] + "' = " + fmt(cols[k][q]) +
                     " (missing; --drop-missing leaves such rows out and counts them)"};
      missing = true;
    }
    if (missing) {
      ++r.dropped;
      continue;
    }
    const double lat = cols[1][q], lon = cols[2][q];
    if (std::abs(lat) > 90.0)
      return Error{path + ": row " + std::to_string(i) + ": " + word + " 'lat' = " + fmt(lat) +
                   " deg: outside -90 .. 90 deg"};
    if (lon < -180.0 || lon > 360.0)
      return Error{path + ": row " + std::to_string(i) + ": " + word + " 'lon' = " + fmt(lon) +
                   " deg: outside -180 .. 360 deg"};
    d.line.push_back(cols[0][q]);
    d.lat_rad.push_back(lat * c::kDegToRad);
    d.lon_rad.push_back(lon * c::kDegToRad);
    d.alt_m.push_back(cols[3][q]);
    d.value_nT.push_back(cols[4][q]);
    if (tt.size() > 0) d.t_s.push_back(tt[q]);
  }
  return r;
}

Result<void> writeSurvey(const std::string& path, const mag::SurveyData& d, const std::string& field_name) {
  const Eigen::Index n = static_cast<Eigen::Index>(d.size());
  auto col = [&](const std::vector<double>& v, double scale) {
    VecX x(n);
    for (Eigen::Index i = 0; i < n; ++i) x[i] = v[static_cast<std::size_t>(i)] * scale;
    return x;
  };
  std::vector<std::pair<std::string, VecX>> cols;
  cols.emplace_back("line", col(d.line, 1.0));
  if (!d.t_s.empty()) cols.emplace_back("tt", col(d.t_s, 1.0));
  cols.emplace_back("lat", col(d.lat_rad, c::kRadToDeg));
  cols.emplace_back("lon", col(d.lon_rad, c::kRadToDeg));
  cols.emplace_back("alt", col(d.alt_m, 1.0));
  cols.emplace_back(field_name, col(d.value_nT, 1.0));
  return writeFlatTable(path, FlatFormat::kHdf5, cols);
}

}  // namespace magvis::io
