#include "magvis/mag/map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::mag {

namespace {

// Solves the natural-spline B-spline coefficient system along one line of n
// samples (stride `s`): c₀ = f₀, c_{n-1} = f_{n-1}, (c_{i-1} + 4cᵢ + c_{i+1})/6 = fᵢ
// inside (Thomas algorithm). In place: f becomes c.
void naturalSplineLine(double* f, int n, int s, std::vector<double>& work) {
  if (n < 3) return;
  // Unknowns c_1..c_{n-2}; the ends are known.
  const int m = n - 2;
  work.assign(static_cast<std::size_t>(2 * m), 0.0);
  double* cp = work.data();      // modified super-diagonal
  double* dp = work.data() + m;  // modified right-hand side
  auto F = [&](int i) -> double& { return f[i * s]; };
  for (int k = 0; k < m; ++k) {
    const int i = k + 1;
    double rhs = 6.0 * F(i);
    if (i == 1) rhs -= F(0);
    if (i == n - 2) rhs -= F(n - 1);
    const double denom = 4.0 - (k > 0 ? cp[k - 1] : 0.0);
    cp[k] = 1.0 / denom;
    dp[k] = (rhs - (k > 0 ? dp[k - 1] : 0.0)) / denom;
  }
  for (int k = m - 1; k >= 0; --k) {
    dp[k] -= (k < m - 1 ? cp[k] * dp[k + 1] : 0.0);
  }
  for (int k = 0; k < m; ++k) F(k + 1) = dp[k];
}

// Uniform cubic B-spline basis at fraction t of a cell, and its derivative.
void bsplineBasis(double t, double w[4], double dw[4]) {
  const double t2 = t * t, t3 = t2 * t, u = 1.0 - t;
  w[0] = u * u * u / 6.0;
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  w[3] = t3 / 6.0;
  dw[0] = -u * u / 2.0;
  dw[1] = (3.0 * t2 - 4.0 * t) / 2.0;
  dw[2] = (-3.0 * t2 + 2.0 * t + 1.0) / 2.0;
  dw[3] = t2 / 2.0;
}

std::string deg(double rad) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", rad * constants::kRadToDeg);
  return b;
}

}  // namespace

Result<void> checkMapSize(std::uint64_t ny, std::uint64_t nx, const std::string& where) {
  const double cells = static_cast<double>(ny) * static_cast<double>(nx);
  if (cells <= static_cast<double>(kMaxMapCells)) return {};
  char b[256];
  std::snprintf(b, sizeof b,
                ": the map declares ny x nx = %llu x %llu = %.3g cells (%.3g GB of values); at most %.3g cells "
                "(%.3g GB) are read",
                static_cast<unsigned long long>(ny), static_cast<unsigned long long>(nx), cells, cells * 8e-9,
                static_cast<double>(kMaxMapCells), static_cast<double>(kMaxMapCells) * 8e-9);
  return Error{where + b};
}

Result<void> checkMapHeader(const MapGrid& g, const std::string& source) {
  auto fail = [&](const std::string& what) { return Error{source + ": " + what}; };
  if (g.nx < 2 || g.ny < 2) {
    return fail("map must have at least 2×2 cells, has ny=" + std::to_string(g.ny) + " nx=" + std::to_string(g.nx));
  }
  if (auto r = checkMapSize(static_cast<std::uint64_t>(g.ny), static_cast<std::uint64_t>(g.nx), source); !r)
    return r.error();
  if (!(g.dlat_rad > 0.0) || !(g.dlon_rad > 0.0) || !std::isfinite(g.dlat_rad) || !std::isfinite(g.dlon_rad)) {
    return fail("grid spacing must be positive (dlat=" + std::to_string(g.dlat_rad) +
                " rad, dlon=" + std::to_string(g.dlon_rad) + " rad)");
  }
  // The axes' ranges: latitudes on the globe, longitudes in either convention
  // (-180..180 or 0..360 deg) spanning at most a turn. A tolerance of 1e-9 deg
  // takes round-off in lat0 + k·dlat.
  constexpr double kTol = 1e-9 * constants::kDegToRad, kHalfPi = constants::kPi / 2.0;
  const double lat_hi = g.lat0_rad + (g.ny - 1) * g.dlat_rad, lon_hi = g.lon0_rad + (g.nx - 1) * g.dlon_rad;
  if (!(g.lat0_rad >= -kHalfPi - kTol && lat_hi <= kHalfPi + kTol))
    return fail("field 'yy' (latitude) runs from " + deg(g.lat0_rad) + " to " + deg(lat_hi) +
                " deg: latitudes are within [-90, 90] deg");
  if (!(g.lon0_rad >= -constants::kPi - kTol && lon_hi <= 2.0 * constants::kPi + kTol))
    return fail("field 'xx' (longitude) runs from " + deg(g.lon0_rad) + " to " + deg(lon_hi) +
                " deg: longitudes are within [-180, 360] deg (-180..180 or 0..360)");
  if (!(lon_hi - g.lon0_rad <= 2.0 * constants::kPi + kTol))
    return fail("field 'xx' (longitude) spans " + deg(lon_hi - g.lon0_rad) + " deg, more than 360 deg");
  if (!std::isfinite(g.alt_m)) return fail("field 'alt' is not finite");
  return {};
}

Result<Map> Map::create(MapGrid g, const std::string& source) {
  auto fail = [&](const std::string& what) { return Error{source + ": " + what}; };
  if (auto r = checkMapHeader(g, source); !r) return r.error();
  const std::size_t n = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
  if (g.values_nT.size() != n) {
    return fail("field 'map' has " + std::to_string(g.values_nT.size()) +
                " values, expected ny×nx = " + std::to_string(n));
  }
  if (!g.mask.empty() && g.mask.size() != n) {
    return fail("field 'mask' has " + std::to_string(g.mask.size()) + " values, expected " + std::to_string(n));
  }
  if (!g.sigma_nT.empty() && g.sigma_nT.size() != n) {
    return fail("field 'std' has " + std::to_string(g.sigma_nT.size()) + " values, expected " + std::to_string(n));
  }
  if (!std::isfinite(g.alt_m)) return fail("field 'alt' is not finite");
  const auto cell = [&](std::size_t k) {
    return "row " + std::to_string(k / static_cast<std::size_t>(g.nx)) + ", column " +
           std::to_string(k % static_cast<std::size_t>(g.nx));
  };
  for (std::size_t k = 0; k < n; ++k) {
    if (!g.mask.empty() && !g.mask[k]) continue;
    if (!std::isfinite(g.values_nT[k]))
      return fail("field 'map' has a non-finite value at " + cell(k) + " outside the mask");
    if (!g.sigma_nT.empty() && !(g.sigma_nT[k] >= 0.0 && std::isfinite(g.sigma_nT[k]))) {
      return fail("field 'std' is " + std::to_string(g.sigma_nT[k]) + " at " + cell(k) +
                  ", a valid cell (a 1σ must be finite and >= 0)");
    }
  }
  Map m(std::move(g));
  for (int i = 0; i < m.g_.ny; ++i) {
    const double lat = m.g_.lat0_rad + i * m.g_.dlat_rad;
    m.inv_m_per_rad_lat_.push_back(1.0 / geo::metresPerRadianLat(lat, m.g_.alt_m));
    m.inv_m_per_rad_lon_.push_back(1.0 / geo::metresPerRadianLon(lat, m.g_.alt_m));
  }
  return m;
}

struct Map::Spline {
  std::once_flag once;
  std::vector<double> coef;
};

Map::Map(MapGrid g) : g_(std::move(g)), spline_(std::make_shared<Spline>()) {}

const std::vector<double>& Map::splineCoefficients() const {
  Spline& s = *spline_;
  std::call_once(s.once, [&] { s.coef = computeSplineCoefficients(g_); });
  return s.coef;
}

bool Map::cellValid(int i, int j) const {
  return g_.mask.empty() || g_.mask[static_cast<std::size_t>(i * g_.nx + j)] != 0;
}

double Map::dxMetres() const {
  const double lat_c = g_.lat0_rad + 0.5 * (g_.ny - 1) * g_.dlat_rad;
  return g_.dlon_rad * geo::metresPerRadianLon(lat_c, g_.alt_m);
}

double Map::dyMetres() const {
  const double lat_c = g_.lat0_rad + 0.5 * (g_.ny - 1) * g_.dlat_rad;
  return g_.dlat_rad * geo::metresPerRadianLat(lat_c, g_.alt_m);
}

MapSummary Map::summary() const {
  MapSummary s{};
  const double r2d = constants::kRadToDeg;
  s.lat_min_deg = g_.lat0_rad * r2d;
  s.lat_max_deg = latMax() * r2d;
  s.lon_min_deg = g_.lon0_rad * r2d;
  s.lon_max_deg = lonMax() * r2d;
  s.dlat_deg = g_.dlat_rad * r2d;
  s.dlon_deg = g_.dlon_rad * r2d;
  s.dy_m = dyMetres();
  s.dx_m = dxMetres();
  s.ny = g_.ny;
  s.nx = g_.nx;
  s.alt_m = g_.alt_m;
  double sum = 0.0, sum2 = 0.0, ssum = 0.0;
  std::size_t n = 0, bad = 0;
  s.has_sigma = hasSigma();
  s.sigma_min_nT = std::numeric_limits<double>::infinity();
  s.sigma_max_nT = -s.sigma_min_nT;
  s.min_nT = std::numeric_limits<double>::infinity();
  s.max_nT = -s.min_nT;
  for (std::size_t k = 0; k < g_.values_nT.size(); ++k) {
    const double v = g_.values_nT[k];
    if ((!g_.mask.empty() && !g_.mask[k]) || !std::isfinite(v)) {
      ++bad;
      continue;
    }
    s.min_nT = std::min(s.min_nT, v);
    s.max_nT = std::max(s.max_nT, v);
    sum += v;
    sum2 += v * v;
    ++n;
    if (s.has_sigma) {
      s.sigma_min_nT = std::min(s.sigma_min_nT, g_.sigma_nT[k]);
      s.sigma_max_nT = std::max(s.sigma_max_nT, g_.sigma_nT[k]);
      ssum += g_.sigma_nT[k];
    }
  }
  s.sigma_mean_nT = ssum / (n > 0 ? static_cast<double>(n) : 1.0);
  if (!s.has_sigma || n == 0) s.sigma_min_nT = s.sigma_max_nT = 0.0;
  const double dn = n > 0 ? static_cast<double>(n) : 1.0;
  s.mean_nT = sum / dn;
  s.rms_nT = std::sqrt(sum2 / dn);
  s.masked_fraction = static_cast<double>(bad) / static_cast<double>(g_.values_nT.size());
  return s;
}

std::vector<double> Map::computeSplineCoefficients(const MapGrid& g) {
  const int nx = g.nx, ny = g.ny, W = nx + 2;
  std::vector<double> coef(static_cast<std::size_t>((ny + 2) * W), 0.0);
  auto C = [&](int i, int j) -> double& { return coef[static_cast<std::size_t>((i + 1) * W + (j + 1))]; };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const double v = g.values_nT[static_cast<std::size_t>(i * nx + j)];
      C(i, j) = std::isfinite(v) ? v : 0.0;
    }
  std::vector<double> work;
  const auto valid = [&](int i, int j) { return g.mask.empty() || g.mask[static_cast<std::size_t>(i * nx + j)] != 0; };
  if (g.mask.empty()) {
    for (int i = 0; i < ny; ++i) naturalSplineLine(&C(i, 0), nx, 1, work);
    for (int j = 0; j < nx; ++j) naturalSplineLine(&C(0, j), ny, W, work);
  } else {
    // Each run of valid cells along a row, then along a column, is its own
    // natural spline: a masked cell ends a run instead of entering the solve
    // as a value (a zero there would pull the coefficients of its neighbours
    // several cells beyond the 4×4 stencil that masks the queries). The
    // coefficients at masked cells are never used: any query whose stencil
    // holds one is invalid.
    for (int i = 0; i < ny; ++i)
      for (int a = 0; a < nx;) {
        if (!valid(i, a)) {
          ++a;
          continue;
        }
        int b = a;
        while (b < nx && valid(i, b)) ++b;
        naturalSplineLine(&C(i, a), b - a, 1, work);
        a = b;
      }
    for (int j = 0; j < nx; ++j)
      for (int a = 0; a < ny;) {
        if (!valid(a, j)) {
          ++a;
          continue;
        }
        int b = a;
        while (b < ny && valid(b, j)) ++b;
        naturalSplineLine(&C(a, j), b - a, W, work);
        a = b;
      }
  }
  // Ghost ring from the natural end condition c₋₁ = 2c₀ - c₁.
  for (int i = 0; i < ny; ++i) {
    C(i, -1) = 2.0 * C(i, 0) - C(i, 1);
    C(i, nx) = 2.0 * C(i, nx - 1) - C(i, nx - 2);
  }
  for (int j = -1; j <= nx; ++j) {
    C(-1, j) = 2.0 * C(0, j) - C(1, j);
    C(ny, j) = 2.0 * C(ny - 1, j) - C(ny - 2, j);
  }
  return coef;
}

MapSample Map::at(double lat, double lon, Interpolation method) const {
  MapSample s;
  // Fractional cell indices; points within 1e-9 of a cell of the edge (round-off
  // in lat0 + k·dlat) count as on the edge.
  constexpr double kEdge = 1e-9;
  double fy = (lat - g_.lat0_rad) / g_.dlat_rad;
  // The longitude into [lon0, lon0 + 360°): the map's convention, whatever
  // the query's (unchanged, to the bit, when it is already there).
  constexpr double kTurn = 2.0 * constants::kPi;
  double dl = lon - g_.lon0_rad;
  if (!(dl >= 0.0 && dl < kTurn)) {
    dl -= kTurn * std::floor(dl / kTurn);
    if (dl > kTurn - kEdge * g_.dlon_rad) dl -= kTurn;  // just west of lon0: on the edge
  }
  double fx = dl / g_.dlon_rad;
  if (!(fy >= -kEdge && fx >= -kEdge && fy <= g_.ny - 1 + kEdge && fx <= g_.nx - 1 + kEdge)) {
    return s;  // off the map, or NaN
  }
  fy = std::clamp(fy, 0.0, static_cast<double>(g_.ny - 1));
  fx = std::clamp(fx, 0.0, static_cast<double>(g_.nx - 1));
  int i = static_cast<int>(fy), j = static_cast<int>(fx);
  if (i == g_.ny - 1) --i;  // the last row/column belongs to the cell below/left
  if (j == g_.nx - 1) --j;
  const double ty = fy - i, tx = fx - j;
  double v = 0.0, dv_dy = 0.0, dv_dx = 0.0;  // per cell index

  if (method == Interpolation::kBilinear) {
    if (!cellValid(i, j) || !cellValid(i + 1, j) || !cellValid(i, j + 1) || !cellValid(i + 1, j + 1)) return s;
    const double a = value(i, j), b = value(i, j + 1), c = value(i + 1, j), d = value(i + 1, j + 1);
    v = a * (1 - tx) * (1 - ty) + b * tx * (1 - ty) + c * (1 - tx) * ty + d * tx * ty;
    dv_dx = (b - a) * (1 - ty) + (d - c) * ty;
    dv_dy = (c - a) * (1 - tx) + (d - b) * tx;
  } else {
    // Masked cells anywhere in the 4×4 data stencil invalidate the point.
    for (int r = std::max(0, i - 1); r <= std::min(g_.ny - 1, i + 2); ++r)
      for (int q = std::max(0, j - 1); q <= std::min(g_.nx - 1, j + 2); ++q)
        if (!cellValid(r, q)) return s;
    double wy[4], dwy[4], wx[4], dwx[4];
    bsplineBasis(ty, wy, dwy);
    bsplineBasis(tx, wx, dwx);
    const int W = g_.nx + 2;
    const std::vector<double>& coef = splineCoefficients();
    for (int r = 0; r < 4; ++r) {
      const double* row = &coef[static_cast<std::size_t>((i + r) * W + j)];  // ghost offset: (i-1)+1
      double sx = 0.0, dsx = 0.0;
      for (int q = 0; q < 4; ++q) {
        sx += wx[q] * row[q];
        dsx += dwx[q] * row[q];
      }
      v += wy[r] * sx;
      dv_dx += wy[r] * dsx;
      dv_dy += dwy[r] * sx;
    }
  }
  s.value_nT = v;
  if (hasSigma()) {
    const auto k = static_cast<std::size_t>(i * g_.nx + j), W = static_cast<std::size_t>(g_.nx);
    const double* sg = g_.sigma_nT.data();
    s.sigma_nT = sg[k] * (1 - tx) * (1 - ty) + sg[k + 1] * tx * (1 - ty) + sg[k + W] * (1 - tx) * ty +
                 sg[k + W + 1] * tx * ty;
  }
  s.d_dlat_nT_per_rad = dv_dy / g_.dlat_rad;
  s.d_dlon_nT_per_rad = dv_dx / g_.dlon_rad;
  const auto ui = static_cast<std::size_t>(i);
  s.dN_nT_per_m = s.d_dlat_nT_per_rad *
                  (inv_m_per_rad_lat_[ui] + ty * (inv_m_per_rad_lat_[ui + 1] - inv_m_per_rad_lat_[ui]));
  s.dE_nT_per_m = s.d_dlon_nT_per_rad *
                  (inv_m_per_rad_lon_[ui] + ty * (inv_m_per_rad_lon_[ui + 1] - inv_m_per_rad_lon_[ui]));
  s.valid = true;
  return s;
}

}  // namespace magvis::mag
