#include "magvis/mag/synthetic_map.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/continuation.hpp"

namespace magvis::mag {

namespace c = magvis::constants;

namespace {

// Seeded white noise on an Ny×Nx grid shaped by the radial filter H(|k|).
std::vector<double> filteredNoise(int Ny, int Nx, double d, std::mt19937_64& rng,
                                  const std::function<double(double)>& H) {
  std::vector<double> v(static_cast<std::size_t>(Ny) * static_cast<std::size_t>(Nx));
  std::normal_distribution<double> n01;
  for (double& x : v) x = n01(rng);
  applyRadialFilter(v, Ny, Nx, d, d, H);
  return v;
}

}  // namespace

Result<Map> synthesizeMap(const SyntheticMapOptions& o) {
  if (!(o.spacing_m > 0.0) || !(o.extent_north_m >= 2 * o.spacing_m) || !(o.extent_east_m >= 2 * o.spacing_m)) {
    return Error{"synthetic map: extent (" + std::to_string(o.extent_north_m) + " × " +
                 std::to_string(o.extent_east_m) + " m) must cover at least 2 cells of spacing " +
                 std::to_string(o.spacing_m) + " m"};
  }
  if (!(o.rms_nT > 0.0)) return Error{"synthetic map: rms_nT must be positive"};
  if (!(o.low_activity >= 0.0 && o.low_activity <= 1.0)) {
    return Error{"synthetic map: low_activity must be in [0, 1], is " + std::to_string(o.low_activity)};
  }
  const int ny = static_cast<int>(std::floor(o.extent_north_m / o.spacing_m)) + 1;
  const int nx = static_cast<int>(std::floor(o.extent_east_m / o.spacing_m)) + 1;
  if (static_cast<double>(ny) * nx > 64e6) return Error{"synthetic map: more than 64 M cells requested"};
  const int Ny = nextSevenSmooth(ny), Nx = nextSevenSmooth(nx);
  const double d = o.spacing_m;
  const double beta = o.spectral_exponent;
  std::mt19937_64 rng(o.seed);

  // 1–2. Fractal source-level field times the activity envelope.
  std::vector<double> field = sourceLevelField(o, Ny, Nx, rng);
  // 3. Up to the map altitude.
  const double h = o.alt_m + o.source_depth_m;
  applyRadialFilter(field, Ny, Nx, d, d, [h](double k) { return std::exp(-k * h); });

  // Crop, remove the mean of the random part.
  std::vector<double> v(static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx));
  double mean = 0.0;
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const double x = field[static_cast<std::size_t>(i) * static_cast<std::size_t>(Nx) + static_cast<std::size_t>(j)];
      v[static_cast<std::size_t>(i * nx + j)] = x;
      mean += x;
    }
  mean /= static_cast<double>(v.size());
  double var = 0.0;
  for (double& x : v) {
    x -= mean;
    var += x * x;
  }
  const double rms_random = std::sqrt(var / static_cast<double>(v.size()));
  for (double& x : v) x *= o.rms_nT / rms_random;

  // 4. Dipoles: vertical dipole at depth z below the observation plane gives a
  // vertical field ∝ (2z² − r²)/R⁵; each peaks at 1–3× the map RMS.
  for (const BuriedDipole& dipole : drawDipoles(o, (ny - 1) * d, (nx - 1) * d, rng)) {
    for (int i = 0; i < ny; ++i)
      for (int j = 0; j < nx; ++j)
        v[static_cast<std::size_t>(i * nx + j)] += dipoleValue(dipole, i * d, j * d, o.alt_m);
  }
  // 5. Final RMS.
  mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  var = 0.0;
  for (double& x : v) {
    x -= mean;
    var += x * x;
  }
  const double scale = o.rms_nT / std::sqrt(var / static_cast<double>(v.size()));
  for (double& x : v) x *= scale;

  MapGrid g;
  const double lat0 = o.lat0_deg * c::kDegToRad;
  const double lat_c = lat0 + 0.5 * o.extent_north_m / geo::metresPerRadianLat(lat0, o.alt_m);
  g.lat0_rad = lat0;
  g.lon0_rad = o.lon0_deg * c::kDegToRad;
  g.dlat_rad = d / geo::metresPerRadianLat(lat_c, o.alt_m);
  g.dlon_rad = d / geo::metresPerRadianLon(lat_c, o.alt_m);
  g.ny = ny;
  g.nx = nx;
  g.alt_m = o.alt_m;
  g.values_nT = std::move(v);
  g.info = "magvis synthetic map: seed " + std::to_string(o.seed) + ", beta " + std::to_string(beta) + ", rms " +
           std::to_string(o.rms_nT) + " nT, spacing " + std::to_string(d) + " m";
  return Map::create(std::move(g), "synthetic map");
}

std::vector<double> sourceLevelField(const SyntheticMapOptions& o, int Ny, int Nx, std::mt19937_64& rng) {
  const double d = o.spacing_m;
  // 1. Fractal source-level field (k = 0 removed: zero mean).
  const double beta = o.spectral_exponent;
  std::vector<double> field = filteredNoise(Ny, Nx, d, rng,
                                            [beta](double k) { return k > 0.0 ? std::pow(k, -0.5 * beta) : 0.0; });
  // 2. Activity envelope from very smooth noise, mapped to [low, 1].
  const double ks = 2.0 * c::kPi / o.envelope_scale_m;
  std::vector<double> env = filteredNoise(Ny, Nx, d, rng, [ks](double k) {
    const double r = k / ks;
    return std::exp(-0.5 * r * r);
  });
  double emin = env[0], emax = env[0];
  for (double e : env) {
    emin = std::min(emin, e);
    emax = std::max(emax, e);
  }
  for (std::size_t q = 0; q < field.size(); ++q) {
    // The lowest ~third of the envelope range is quiet, the top third fully
    // active, with a smoothstep between.
    const double u = emax > emin ? (env[q] - emin) / (emax - emin) : 1.0;
    const double t = std::clamp((u - 0.35) / 0.3, 0.0, 1.0);
    const double s = t * t * (3.0 - 2.0 * t);
    field[q] *= o.low_activity + (1.0 - o.low_activity) * s;
  }
  return field;
}

std::vector<BuriedDipole> drawDipoles(const SyntheticMapOptions& o, double extent_north_m, double extent_east_m,
                                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(0.0, extent_east_m), uy(0.0, extent_north_m), ua(1.0, 3.0);
  std::bernoulli_distribution sign(0.5);
  std::vector<BuriedDipole> dipoles;
  for (int k = 0; k < o.dipoles; ++k) {
    BuriedDipole b;
    const double x0 = ux(rng), y0 = uy(rng);
    // Each peaks at 1–3× the map RMS (the operands in this order: the draws
    // are part of every seed's map).
    const double peak = ua(rng) * o.rms_nT * (sign(rng) ? 1.0 : -1.0);
    b.east_m = x0;
    b.north_m = y0;
    b.peak_nT = peak;
    b.depth_m = o.dipole_depth_m;
    b.ref_alt_m = o.alt_m;
    dipoles.push_back(b);
  }
  return dipoles;
}

double dipoleValue(const BuriedDipole& b, double north_m, double east_m, double alt_m) {
  // Vertical dipole at depth z below the observation point: vertical field
  // ∝ (2z² − r²)/R⁵, normalized to peak_nT straight above at ref_alt_m.
  const double dx = east_m - b.east_m, dy = north_m - b.north_m;
  const double z = alt_m + b.depth_m, z0 = b.ref_alt_m + b.depth_m;
  const double r2 = dx * dx + dy * dy, R2 = r2 + z * z;
  return b.peak_nT * (2.0 * z * z - r2) * std::pow(z0, 3) / (2.0 * std::pow(R2, 2.5));
}

DipoleFieldSample dipoleField(const BuriedDipole& b, double north_m, double east_m, double alt_m) {
  const double dx = east_m - b.east_m, dy = north_m - b.north_m;
  const double z = alt_m + b.depth_m, z0 = b.ref_alt_m + b.depth_m;
  const double r2 = dx * dx + dy * dy, R2 = r2 + z * z;
  const double m = b.peak_nT * z0 * z0 * z0 / 2.0;  // B = m (2z² − r²)/R⁵
  const double R5 = R2 * R2 * std::sqrt(R2), R7 = R5 * R2;
  DipoleFieldSample s;
  s.value_nT = m * (2.0 * z * z - r2) / R5;  // dipoleValue to round-off
  const double horizontal = m * (3.0 * r2 - 12.0 * z * z) / R7;
  s.dE_nT_per_m = horizontal * dx;
  s.dN_nT_per_m = horizontal * dy;
  s.dU_nT_per_m = m * z * (9.0 * r2 - 6.0 * z * z) / R7;
  return s;
}

}  // namespace magvis::mag
