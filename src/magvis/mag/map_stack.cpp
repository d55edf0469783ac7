#include "magvis/mag/map_stack.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace magvis::mag {

Result<MapStack> MapStack::build(const Map& base, std::vector<double> alts, const ContinuationOptions& o,
                                 bool vertical_derivatives) {
  std::sort(alts.begin(), alts.end());
  alts.erase(std::unique(alts.begin(), alts.end()), alts.end());
  if (alts.size() < 2) return Error{"map stack: needs at least two distinct altitudes"};
  MapStack s;
  for (double a : alts) {
    const double dz = a - base.grid().alt_m;
    if (dz == 0.0) {
      s.levels_.push_back(base);
      continue;
    }
    auto m = continueMap(base, dz, o);
    if (!m) return Error{"map stack: level " + std::to_string(a) + " m: " + m.error().message};
    if (base.hasSigma() && !m->hasSigma()) {
      // The base's 1σ at every level: continuing up attenuates the map's
      // errors as it does the field, so this is an upper bound above it.
      MapGrid g = m->grid();
      g.sigma_nT = base.grid().sigma_nT;
      auto with = Map::create(std::move(g), "map stack");
      if (!with) return Error{"map stack: level " + std::to_string(a) + " m: " + with.error().message};
      m = std::move(with);
    }
    s.levels_.push_back(std::move(*m));
  }
  if (vertical_derivatives) {
    ContinuationOptions od = o;
    od.vertical_derivative = true;
    for (double a : alts) {
      auto d = continueMap(base, a - base.grid().alt_m, od);
      if (!d) return Error{"map stack: vertical derivative at " + std::to_string(a) + " m: " + d.error().message};
      s.dup_.push_back(std::move(*d));
    }
  }
  return s;
}

StackSample MapStack::at(double lat, double lon, double alt, Interpolation method) const {
  StackSample out;
  const double lo_alt = levels_.front().grid().alt_m, hi_alt = levels_.back().grid().alt_m;
  if (!(alt >= lo_alt && alt <= hi_alt)) return out;
  std::size_t k = 0;
  while (k + 2 < levels_.size() && levels_[k + 1].grid().alt_m < alt) ++k;
  const Map& a = levels_[k];
  const Map& b = levels_[k + 1];
  const MapSample sa = a.at(lat, lon, method), sb = b.at(lat, lon, method);
  if (!sa.valid || !sb.valid) return out;
  const double dz = b.grid().alt_m - a.grid().alt_m;
  const double w = (alt - a.grid().alt_m) / dz;
  auto mix = [w](double x, double y) { return x + w * (y - x); };
  if (!dup_.empty()) {
    const MapSample da = dup_[k].at(lat, lon, method), db = dup_[k + 1].at(lat, lon, method);
    if (!da.valid || !db.valid) return out;
    // Cubic Hermite basis on [0, 1] and its derivative.
    const double t = w, t2 = t * t, t3 = t2 * t;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + t) * dz, h01 = -2 * t3 + 3 * t2, h11 = (t3 - t2) * dz;
    const double g00 = (6 * t2 - 6 * t) / dz, g10 = 3 * t2 - 4 * t + 1, g01 = (-6 * t2 + 6 * t) / dz,
                 g11 = 3 * t2 - 2 * t;
    auto herm = [&](double va, double dva, double vb, double dvb) {
      return h00 * va + h10 * dva + h01 * vb + h11 * dvb;
    };
    out.map.value_nT = herm(sa.value_nT, da.value_nT, sb.value_nT, db.value_nT);
    out.map.d_dlat_nT_per_rad = herm(sa.d_dlat_nT_per_rad, da.d_dlat_nT_per_rad, sb.d_dlat_nT_per_rad,
                                     db.d_dlat_nT_per_rad);
    out.map.d_dlon_nT_per_rad = herm(sa.d_dlon_nT_per_rad, da.d_dlon_nT_per_rad, sb.d_dlon_nT_per_rad,
                                     db.d_dlon_nT_per_rad);
    out.map.dN_nT_per_m = herm(sa.dN_nT_per_m, da.dN_nT_per_m, sb.dN_nT_per_m, db.dN_nT_per_m);
    out.map.dE_nT_per_m = herm(sa.dE_nT_per_m, da.dE_nT_per_m, sb.dE_nT_per_m, db.dE_nT_per_m);
    out.map.sigma_nT = mix(sa.sigma_nT, sb.sigma_nT);
    out.map.valid = true;
    out.dUp_nT_per_m = g00 * sa.value_nT + g10 * da.value_nT + g01 * sb.value_nT + g11 * db.value_nT;
    out.valid = true;
    return out;
  }
  out.map.value_nT = mix(sa.value_nT, sb.value_nT);
  out.map.d_dlat_nT_per_rad = mix(sa.d_dlat_nT_per_rad, sb.d_dlat_nT_per_rad);
  out.map.d_dlon_nT_per_rad = mix(sa.d_dlon_nT_per_rad, sb.d_dlon_nT_per_rad);
  out.map.dN_nT_per_m = mix(sa.dN_nT_per_m, sb.dN_nT_per_m);
  out.map.dE_nT_per_m = mix(sa.dE_nT_per_m, sb.dE_nT_per_m);
  out.map.sigma_nT = mix(sa.sigma_nT, sb.sigma_nT);
  out.map.valid = true;
  out.dUp_nT_per_m = (sb.value_nT - sa.value_nT) / dz;
  out.valid = true;
  return out;
}

}  // namespace magvis::mag
