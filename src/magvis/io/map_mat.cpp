// Anomaly maps in MATLAB v5 .mat files (matio): MagNav.jl's layout, the
// variables map (ny × nx, rows at yy), xx, yy [deg], alt [m] and an optional
// mask, at the root or as the fields of one struct (MagNav.jl's map_data).
// MATLAB stores matrices column by column; the grid is handed over row-major.
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>

#include "magvis/core/constants.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/io/matio_handles.hpp"

namespace magvis::io {

namespace {

namespace c = magvis::constants;

// A real double array's values, column-major as MATLAB stores them, and its dims.
std::optional<std::pair<std::vector<double>, std::vector<std::size_t>>> doubles(const matvar_t* v) {
  if (v == nullptr || v->class_type != MAT_C_DOUBLE || v->data_type != MAT_T_DOUBLE || v->isComplex || !v->data)
    return std::nullopt;
  std::size_t n = 1;
  std::vector<std::size_t> dims;
  for (int k = 0; k < v->rank; ++k) {
    dims.push_back(v->dims[k]);
    n *= v->dims[k];
  }
  std::vector<double> out(n);
  std::memcpy(out.data(), v->data, n * sizeof(double));
  return std::make_pair(std::move(out), dims);
}

}  // namespace

Result<mag::Map> readMapMat(const std::string& path) {
  if (auto r = checkMat5Elements(path); !r) return r.error();
  MatFile mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) return Error{path + ": matio cannot open it as a MATLAB file"};
  // Every variable's declared size (and its struct fields'), from the headers
  // alone, before any data is read.
  for (;;) {
    MatVar v(Mat_VarReadNextInfo(mat.get()));
    if (!v) break;
    const auto check = [&](const matvar_t* x, const std::string& name) -> Result<void> {
      std::uint64_t rows = x->rank > 0 ? x->dims[0] : 1, cols = 1;
      for (int k = 1; k < x->rank; ++k) cols *= x->dims[k];
      return mag::checkMapSize(rows, cols, path + ": variable '" + name + "'");
    };
    const std::string name = v->name ? v->name : "?";
    if (auto r = check(v.get(), name); !r) return r.error();
    if (v->class_type == MAT_C_STRUCT) {
      const unsigned n = Mat_VarGetNumberOfFields(v.get());
      char* const* names = Mat_VarGetStructFieldnames(v.get());
      for (unsigned k = 0; k < n && names; ++k)
        if (const matvar_t* f = Mat_VarGetStructFieldByName(v.get(), names[k], 0))
          if (auto r = check(f, name + "." + names[k]); !r) return r.error();
    }
  }
  Mat_Rewind(mat.get());
  // The fields: root variables, or those of the one struct that holds `map`.
  std::vector<MatVar> vars;
  for (;;) {
    MatVar v(Mat_VarReadNext(mat.get()));
    if (!v) break;
    vars.push_back(std::move(v));
  }
  const auto field = [&](const char* name) -> const matvar_t* {
    for (const auto& v : vars) {
      if (v->name && std::strcmp(v->name, name) == 0 && v->class_type != MAT_C_STRUCT) return v.get();
      if (v->class_type == MAT_C_STRUCT)
        if (const matvar_t* f = Mat_VarGetStructFieldByName(v.get(), name, 0)) return f;
    }
    return nullptr;
  };
  const auto get = [&](const char* name) -> Result<std::pair<std::vector<double>, std::vector<std::size_t>>> {
    const matvar_t* v = field(name);
    if (!v) return Error{path + ": no variable '" + name + "' (at the root or in a struct such as map_data)"};
    auto d = doubles(v);
    if (!d) return Error{path + ": variable '" + std::string(name) + "' is not a real double array"};
    return *d;
  };
  auto xx = get("xx"), yy = get("yy"), map = get("map"), alt = get("alt");
  if (!xx) return xx.error();
  if (!yy) return yy.error();
  if (!map) return map.error();
  if (!alt) return alt.error();
  const std::size_t nx = xx->first.size(), ny = yy->first.size();
  if (map->second.size() != 2 || map->second[0] != ny || map->second[1] != nx)
    return Error{path + ": variable 'map' is " +
                 (map->second.size() == 2 ? std::to_string(map->second[0]) + " x " + std::to_string(map->second[1])
                                          : std::string("not 2-D")) +
                 ", 'yy' has " + std::to_string(ny) + " and 'xx' " + std::to_string(nx) + " values (ny x nx)"};
  if (alt->first.size() != 1)
    return Error{path + ": variable 'alt' has " + std::to_string(alt->first.size()) +
                 " values; only a constant-altitude map (scalar 'alt') is supported"};
  const auto rowMajor = [&](const std::vector<double>& col_major) {
    std::vector<double> r(col_major.size());
    for (std::size_t i = 0; i < ny; ++i)
      for (std::size_t j = 0; j < nx; ++j) r[i * nx + j] = col_major[j * ny + i];
    return r;
  };
  MapAxes axes;
  axes.xx_deg = xx->first;
  axes.yy_deg = yy->first;
  axes.alt_m = alt->first[0];
  axes.values_nT = rowMajor(map->first);
  if (const matvar_t* m = field("mask")) {
    auto d = doubles(m);
    if (!d || d->second.size() != 2 || d->second[0] != ny || d->second[1] != nx)
      return Error{path + ": variable 'mask' is not a real double array of the map's shape"};
    axes.mask = rowMajor(d->first);
  }
  if (const matvar_t* m = field("std")) {
    auto d = doubles(m);
    if (!d || d->second.size() != 2 || d->second[0] != ny || d->second[1] != nx)
      return Error{path + ": variable 'std' is not a real double array of the map's shape"};
    axes.sigma_nT = rowMajor(d->first);
  }
  return mapFromAxes(std::move(axes), path);
}

Result<void> writeMapMat(const std::string& path, const mag::Map& map) {
  const mag::MapGrid& g = map.grid();
  const auto ny = static_cast<std::size_t>(g.ny), nx = static_cast<std::size_t>(g.nx);
  MatFile mat(Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5));
  if (!mat) return Error{path + ": cannot be created as a MATLAB v5 file"};
  std::vector<double> col(ny * nx), xx(nx), yy(ny), mask;
  for (std::size_t i = 0; i < ny; ++i)
    for (std::size_t j = 0; j < nx; ++j) col[j * ny + i] = g.values_nT[i * nx + j];
  for (std::size_t j = 0; j < nx; ++j) xx[j] = (g.lon0_rad + static_cast<double>(j) * g.dlon_rad) * c::kRadToDeg;
  for (std::size_t i = 0; i < ny; ++i) yy[i] = (g.lat0_rad + static_cast<double>(i) * g.dlat_rad) * c::kRadToDeg;
  double alt = g.alt_m;
  const auto put = [&](const char* name, std::size_t rows, std::size_t cols, double* data) -> Result<void> {
    std::size_t dims[2] = {rows, cols};
    MatVar v(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data, MAT_F_DONT_COPY_DATA));
    if (!v || Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_NONE) != 0)
      return Error{path + ": variable '" + name + "' cannot be written"};
    return {};
  };
  if (auto r = put("map", ny, nx, col.data()); !r) return r;
  if (auto r = put("xx", nx, 1, xx.data()); !r) return r;
  if (auto r = put("yy", ny, 1, yy.data()); !r) return r;
  if (auto r = put("alt", 1, 1, &alt); !r) return r;
  if (!g.mask.empty()) {
    mask.resize(ny * nx);
    for (std::size_t i = 0; i < ny; ++i)
      for (std::size_t j = 0; j < nx; ++j) mask[j * ny + i] = g.mask[i * nx + j];
    if (auto r = put("mask", ny, nx, mask.data()); !r) return r;
  }
  if (!g.sigma_nT.empty()) {
    std::vector<double> sd(ny * nx);
    for (std::size_t i = 0; i < ny; ++i)
      for (std::size_t j = 0; j < nx; ++j) sd[j * ny + i] = g.sigma_nT[i * nx + j];
    if (auto r = put("std", ny, nx, sd.data()); !r) return r;
  }
  return {};
}

}  // namespace magvis::io
