#include "magvis/mag/map_stack.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace magvis::mag {

namespace {
// The continuation 1σ grid of a level (mag/map_stack.hpp): ½ (a − b) about
// its mean over the cells valid in both, as an RMS over a window of
// radius_cells around each cell (a summed-area table); masked where either is.
Result<Map> halfSpread(const Map& a, const Map& b, int radius_cells) {
  const MapGrid &ga = a.grid(), &gb = b.grid();
  const int ny = ga.ny, nx = ga.nx;
  const std::size_t n = ga.values_nT.size();
  std::vector<double> d(n, 0.0);
  std::vector<std::uint8_t> ok(n, 0);
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if ((!ga.mask.empty() && !ga.mask[i]) || (!gb.mask.empty() && !gb.mask[i])) continue;
    const double x = ga.values_nT[i] - gb.values_nT[i];
    if (!std::isfinite(x)) continue;
    d[i] = x;
    ok[i] = 1;
    sum += x;
    ++count;
  }
  const double mean = count > 0 ? sum / static_cast<double>(count) : 0.0;
  // Summed-area tables of (½(d − mean))² and of the valid cells, (ny+1)(nx+1).
  const auto W = static_cast<std::size_t>(nx) + 1;
  std::vector<double> s2((static_cast<std::size_t>(ny) + 1) * W, 0.0), sc(s2.size(), 0.0);
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const std::size_t c = static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j);
      const double h = ok[c] ? 0.5 * (d[c] - mean) : 0.0;
      const std::size_t q = (static_cast<std::size_t>(i) + 1) * W + static_cast<std::size_t>(j) + 1;
      s2[q] = h * h + s2[q - 1] + s2[q - W] - s2[q - W - 1];
      sc[q] = ok[c] + sc[q - 1] + sc[q - W] - sc[q - W - 1];
    }
  MapGrid g = ga;
  g.sigma_nT.clear();
  g.mask.assign(n, 0);
  g.info = "continuation 1σ";
  auto box = [&](const std::vector<double>& t, int i0, int j0, int i1, int j1) {
    const auto at = [&](int i, int j) { return t[static_cast<std::size_t>(i) * W + static_cast<std::size_t>(j)]; };
    return at(i1, j1) - at(i0, j1) - at(i1, j0) + at(i0, j0);
  };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const std::size_t c = static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j);
      const int i0 = std::max(0, i - radius_cells), i1 = std::min(ny, i + radius_cells + 1);
      const int j0 = std::max(0, j - radius_cells), j1 = std::min(nx, j + radius_cells + 1);
      const double cells = box(sc, i0, j0, i1, j1);
      g.values_nT[c] = cells > 0.0 ? std::sqrt(std::max(0.0, box(s2, i0, j0, i1, j1) / cells)) : 0.0;
      g.mask[c] = ok[c];
    }
  return Map::create(std::move(g), "continuation 1σ");
}
}  // namespace

Result<MapStack> MapStack::build(const Map& base, std::vector<double> alts, const ContinuationOptions& o,
                                 bool vertical_derivatives, bool error_terms) {
  std::sort(alts.begin(), alts.end());
  alts.erase(std::unique(alts.begin(), alts.end()), alts.end());
  if (alts.size() < 2) return Error{"map stack: needs at least two distinct altitudes"};
  MapStack s;
  s.base_alt_m_ = base.grid().alt_m;
  if (error_terms) {
    auto u = fitUnresolvedPower(base);
    if (!u) return Error{"map stack: " + u.error().message};
    s.unresolved_ = *u;
  }
  for (double a : alts) {
    const double dz = a - base.grid().alt_m;
    if (dz == 0.0) {
      s.levels_.push_back(base);
      if (!error_terms) continue;
      MapGrid zero = base.grid();
      std::fill(zero.values_nT.begin(), zero.values_nT.end(), 0.0);
      zero.sigma_nT.clear();
      auto z = Map::create(std::move(zero), "continuation 1σ");
      if (!z) return Error{"map stack: " + z.error().message};
      s.continuation_.push_back(std::move(*z));
      continue;
    }
    auto m = continueMap(base, dz, o);
    if (!m) return Error{"map stack: level " + std::to_string(a) + " m: " + m.error().message};
    if (base.hasSigma() && !m->hasSigma()) {
      // The base's 1σ at every level: continuing up attenuates the map's
      // errors as it does the field, so this is an upper bound above it
      // (the navigator scales it by mag/map_error.hpp's continuedErrorFactor).
      MapGrid g = m->grid();
      g.sigma_nT = base.grid().sigma_nT;
      auto with = Map::create(std::move(g), "map stack");
      if (!with) return Error{"map stack: level " + std::to_string(a) + " m: " + with.error().message};
      m = std::move(with);
    }
    if (error_terms) {
      ContinuationOptions other = o;
      other.pad = true;
      other.pad_factor = o.pad ? 0.1 * o.pad_factor : 1.0;
      auto alt = continueMap(base, dz, other);
      if (!alt) return Error{"map stack: level " + std::to_string(a) + " m: " + alt.error().message};
      const GridSpacing sp = spacingMetres(m->grid());
      const int radius = std::max(2, static_cast<int>(std::lround(std::abs(dz) / std::max(sp.dx_m, sp.dy_m))));
      auto spread = halfSpread(*m, *alt, radius);
      if (!spread) return Error{"map stack: level " + std::to_string(a) + " m: " + spread.error().message};
      s.continuation_.push_back(std::move(*spread));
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

std::size_t MapStack::levelBelow(double alt) const {
  std::size_t k = 0;
  while (k + 2 < levels_.size() && levels_[k + 1].grid().alt_m < alt) ++k;
  return k;
}

StackError MapStack::errorAt(double lat, double lon, double alt) const {
  StackError out;
  out.unresolved_nT = unresolved_.sigmaNT(alt - base_alt_m_);
  if (continuation_.empty()) return out;
  const std::size_t k = levelBelow(alt);
  const double za = levels_[k].grid().alt_m, zb = levels_[k + 1].grid().alt_m;
  const double w = std::clamp((alt - za) / (zb - za), 0.0, 1.0);
  const MapSample ca = continuation_[k].at(lat, lon), cb = continuation_[k + 1].at(lat, lon);
  const double va = ca.valid ? ca.value_nT : 0.0, vb = cb.valid ? cb.value_nT : 0.0;
  out.continuation_nT = va + w * (vb - va);
  return out;
}

StackSample MapStack::at(double lat, double lon, double alt, Interpolation method) const {
  StackSample out;
  const double lo_alt = levels_.front().grid().alt_m, hi_alt = levels_.back().grid().alt_m;
  if (!(alt >= lo_alt && alt <= hi_alt)) return out;
  const std::size_t k = levelBelow(alt);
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
