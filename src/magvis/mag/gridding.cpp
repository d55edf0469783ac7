#include "magvis/mag/gridding.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "magvis/core/constants.hpp"
#include "magvis/core/eigen.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::mag {

namespace c = magvis::constants;

namespace {

std::string fmt(double v, int prec = 6) {
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

Result<void> checkSurvey(const SurveyData& d) {
  const std::size_t n = d.value_nT.size();
  const std::pair<const std::vector<double>*, const char*> cols[] = {
      {&d.lat_rad, "lat"}, {&d.lon_rad, "lon"}, {&d.alt_m, "alt"}, {&d.line, "line"}};
  for (const auto& [v, name] : cols)
    if (v->size() != n)
      return Error{std::string("survey: column '") + name + "' has " + std::to_string(v->size()) +
                   " samples, the field has " + std::to_string(n)};
  for (std::size_t i = 0; i < n; ++i) {
    const double vals[] = {d.lat_rad[i], d.lon_rad[i], d.alt_m[i], d.value_nT[i], d.line[i]};
    const char* names[] = {"lat", "lon", "alt", "field", "line"};
    for (int k = 0; k < 5; ++k)
      if (!std::isfinite(vals[k]))
        return Error{std::string("survey: sample ") + std::to_string(i) + ": " + names[k] + " = " + fmt(vals[k]) +
                     " is not a finite number"};
  }
  return {};
}

double len2(double a, double b) { return std::sqrt(a * a + b * b); }

// Local plane about a reference point: x east, y north [m].
struct Plane {
  double lat0, lon0, m_lat, m_lon;
  Plane(double lat, double lon, double alt)
      : lat0(lat), lon0(lon), m_lat(geo::metresPerRadianLat(lat, alt)), m_lon(geo::metresPerRadianLon(lat, alt)) {}
  double x(double lon) const { return (lon - lon0) * m_lon; }
  double y(double lat) const { return (lat - lat0) * m_lat; }
};

// Runs of consecutive samples of one line number.
struct Run {
  std::size_t begin, end;  // [begin, end)
  int line;                // index into the line numbers
};

std::vector<Run> runsOf(const SurveyData& d, std::vector<double>& lines) {
  std::unordered_map<double, int> index;
  std::vector<Run> runs;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i == 0 || d.line[i] != d.line[i - 1]) {
      auto [it, fresh] = index.emplace(d.line[i], static_cast<int>(lines.size()));
      if (fresh) lines.push_back(d.line[i]);
      runs.push_back({i, i + 1, it->second});
    } else {
      runs.back().end = i + 1;
    }
  }
  return runs;
}

struct Crossing {
  int a, b;  // line indices
  double va, vb;
};

// Every crossing of segments of different lines, found through a bucket grid.
std::vector<Crossing> findCrossings(const SurveyData& d, const std::vector<Run>& runs, const Plane& p) {
  std::vector<double> x(d.size()), y(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    x[i] = p.x(d.lon_rad[i]);
    y[i] = p.y(d.lat_rad[i]);
  }
  // Segments: consecutive samples of a run; a step far above the typical one
  // is a gap in the line, not a segment.
  std::vector<double> steps;
  for (const Run& r : runs)
    for (std::size_t i = r.begin + 1; i < r.end; ++i) steps.push_back(len2(x[i] - x[i - 1], y[i] - y[i - 1]));
  if (steps.empty()) return {};
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double median = std::max(steps[steps.size() / 2], 1e-3);
  const double max_step = 20.0 * median;
  const double bucket = std::max(16.0 * median, 1.0);
  struct Seg {
    std::size_t i;  // from sample i to i + 1
    int line;
  };
  std::unordered_map<std::int64_t, std::vector<Seg>> grid;
  auto key = [](std::int64_t bx, std::int64_t by) { return bx * 2'000'003 + by; };
  for (const Run& r : runs)
    for (std::size_t i = r.begin; i + 1 < r.end; ++i) {
      if (len2(x[i + 1] - x[i], y[i + 1] - y[i]) > max_step) continue;
      const auto bx0 = static_cast<std::int64_t>(std::floor(std::min(x[i], x[i + 1]) / bucket));
      const auto bx1 = static_cast<std::int64_t>(std::floor(std::max(x[i], x[i + 1]) / bucket));
      const auto by0 = static_cast<std::int64_t>(std::floor(std::min(y[i], y[i + 1]) / bucket));
      const auto by1 = static_cast<std::int64_t>(std::floor(std::max(y[i], y[i + 1]) / bucket));
      for (auto bx = bx0; bx <= bx1; ++bx)
        for (auto by = by0; by <= by1; ++by) grid[key(bx, by)].push_back({i, r.line});
    }
  std::vector<Crossing> out;
  for (const auto& [k, segs] : grid) {
    for (std::size_t u = 0; u < segs.size(); ++u)
      for (std::size_t w = u + 1; w < segs.size(); ++w) {
        if (segs[u].line == segs[w].line) continue;
        const std::size_t i = segs[u].i, j = segs[w].i;
        const double rx = x[i + 1] - x[i], ry = y[i + 1] - y[i];
        const double sx = x[j + 1] - x[j], sy = y[j + 1] - y[j];
        const double den = rx * sy - ry * sx;
        if (std::abs(den) < 1e-12 * (rx * rx + ry * ry + sx * sx + sy * sy)) continue;  // parallel
        const double qx = x[j] - x[i], qy = y[j] - y[i];
        const double t = (qx * sy - qy * sx) / den, s = (qx * ry - qy * rx) / den;
        if (t < 0.0 || t >= 1.0 || s < 0.0 || s >= 1.0) continue;
        // Count the crossing once: in the bucket that holds the point.
        const double cx = x[i] + t * rx, cy = y[i] + t * ry;
        if (key(static_cast<std::int64_t>(std::floor(cx / bucket)),
                static_cast<std::int64_t>(std::floor(cy / bucket))) != k)
          continue;
        const double va = d.value_nT[i] + t * (d.value_nT[i + 1] - d.value_nT[i]);
        const double vb = d.value_nT[j] + s * (d.value_nT[j + 1] - d.value_nT[j]);
        out.push_back({segs[u].line, segs[w].line, va, vb});
      }
  }
  // The bucket map's order is unspecified: sort for reproducible results.
  std::sort(out.begin(), out.end(), [](const Crossing& l, const Crossing& r) {
    return std::tie(l.a, l.b, l.va, l.vb) < std::tie(r.a, r.b, r.va, r.vb);
  });
  return out;
}

double centreLat(const SurveyData& d) {
  const auto [lo, hi] = std::minmax_element(d.lat_rad.begin(), d.lat_rad.end());
  return 0.5 * (*lo + *hi);
}
double centreLon(const SurveyData& d) {
  const auto [lo, hi] = std::minmax_element(d.lon_rad.begin(), d.lon_rad.end());
  return 0.5 * (*lo + *hi);
}
double meanAlt(const SurveyData& d) {
  return std::accumulate(d.alt_m.begin(), d.alt_m.end(), 0.0) / static_cast<double>(d.size());
}

// Natural cubic spline through (s, v), s strictly increasing: second
// derivatives at the knots (tridiagonal solve).
std::vector<double> splineSecond(const std::vector<double>& s, const std::vector<double>& v) {
  const std::size_t n = s.size();
  std::vector<double> m(n, 0.0), c2(n, 0.0), r(n, 0.0);
  if (n < 3) return m;
  // Thomas algorithm on the interior knots.
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = s[i] - s[i - 1], h1 = s[i + 1] - s[i];
    const double a = h0 / 6.0, b = (h0 + h1) / 3.0, cc = h1 / 6.0;
    const double rhs = (v[i + 1] - v[i]) / h1 - (v[i] - v[i - 1]) / h0;
    const double den = b - a * c2[i - 1];
    c2[i] = cc / den;
    r[i] = (rhs - a * r[i - 1]) / den;
  }
  for (std::size_t i = n - 1; i-- > 1;) m[i] = r[i] - c2[i] * m[i + 1];
  return m;
}

double splineAt(const std::vector<double>& s, const std::vector<double>& v, const std::vector<double>& m, std::size_t k,
                double q) {
  const double h = s[k + 1] - s[k];
  const double A = (s[k + 1] - q) / h, B = (q - s[k]) / h;
  return A * v[k] + B * v[k + 1] + ((A * A * A - A) * m[k] + (B * B * B - B) * m[k + 1]) * h * h / 6.0;
}

// Distance flown along each run to every sample [m].
std::vector<double> arcLengths(const SurveyData& d, const std::vector<Run>& runs, const Plane& p) {
  std::vector<double> arc(d.size(), 0.0);
  for (const Run& r : runs)
    for (std::size_t i = r.begin + 1; i < r.end; ++i)
      arc[i] = arc[i - 1] + len2(p.x(d.lon_rad[i]) - p.x(d.lon_rad[i - 1]), p.y(d.lat_rad[i]) - p.y(d.lat_rad[i - 1]));
  return arc;
}

// A natural cubic spline along a run through knots at least S apart: the
// knots' sample indices, their arc lengths, values and second derivatives.
struct KnotSpline {
  std::vector<std::size_t> knots;
  std::vector<double> ks, kv, m;
};

KnotSpline knotSpline(const SurveyData& d, const std::vector<double>& arc, const Run& r, double S) {
  KnotSpline sp;
  for (std::size_t i = r.begin; i < r.end; ++i)
    if (sp.knots.empty() || arc[i] >= arc[sp.knots.back()] + S) sp.knots.push_back(i);
  for (std::size_t k : sp.knots) {
    sp.ks.push_back(arc[k]);
    sp.kv.push_back(d.value_nT[k]);
  }
  sp.m = splineSecond(sp.ks, sp.kv);
  return sp;
}

// e(d): RMS error of natural cubic splines through knots 2d apart along the
// lines, at the samples nearest their midpoints.
std::vector<std::pair<double, double>> interpolationError(const SurveyData& d, const std::vector<Run>& runs,
                                                          const Plane& p, double d_min, double d_max) {
  const std::vector<double> arc = arcLengths(d, runs, p);
  std::vector<std::pair<double, double>> table;
  for (double dist = d_min; dist <= d_max * 1.0001; dist *= 1.25) {
    const double S = 2.0 * dist;
    double sum = 0.0;
    std::size_t n = 0;
    for (const Run& r : runs) {
      const KnotSpline sp = knotSpline(d, arc, r, S);
      const auto& [knots, ks, kv, m] = sp;
      if (knots.size() < 4) continue;
      // The end intervals of a natural spline are not the interior's: skip them.
      for (std::size_t q = 1; q + 2 < knots.size(); ++q) {
        const double mid = 0.5 * (ks[q] + ks[q + 1]);
        std::size_t best = knots[q];
        for (std::size_t i = knots[q]; i <= knots[q + 1]; ++i)
          if (std::abs(arc[i] - mid) < std::abs(arc[best] - mid)) best = i;
        if (std::abs(arc[best] - mid) > 0.25 * (ks[q + 1] - ks[q])) continue;
        const double e = d.value_nT[best] - splineAt(ks, kv, m, q, arc[best]);
        sum += e * e;
        ++n;
      }
    }
    if (n < 20) break;
    table.emplace_back(dist, std::sqrt(sum / static_cast<double>(n)));
  }
  return table;
}

// 1-D squared Euclidean distance transform of f (0 at seeds, +inf elsewhere)
// by the lower envelope of parabolas (Felzenszwalb & Huttenlocher 2012).
void edt1d(const std::vector<double>& f, std::vector<double>& out) {
  const int n = static_cast<int>(f.size());
  std::vector<int> v(static_cast<std::size_t>(n));
  std::vector<double> z(static_cast<std::size_t>(n) + 1);
  const double inf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!std::isfinite(f[static_cast<std::size_t>(q)])) continue;
    while (k >= 0) {
      const int p = v[static_cast<std::size_t>(k)];
      const double s = ((f[static_cast<std::size_t>(q)] + q * q) - (f[static_cast<std::size_t>(p)] + p * p)) /
                       (2.0 * (q - p));
      if (s <= z[static_cast<std::size_t>(k)]) {
        --k;
        continue;
      }
      ++k;
      v[static_cast<std::size_t>(k)] = q;
      z[static_cast<std::size_t>(k)] = s;
      z[static_cast<std::size_t>(k) + 1] = inf;
      break;
    }
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
    }
  }
  out.assign(static_cast<std::size_t>(n), inf);
  if (k < 0) return;
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<std::size_t>(j) + 1] < q) ++j;
    const int p = v[static_cast<std::size_t>(j)];
    out[static_cast<std::size_t>(q)] = (q - p) * (q - p) + f[static_cast<std::size_t>(p)];
  }
}

// Squared distance [cells²] of every node to the nearest node holding data.
std::vector<double> squaredDistanceTransform(const std::vector<std::vector<std::size_t>>& bucket, int ny, int nx) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> d(bucket.size(), inf), f, out;
  for (std::size_t q = 0; q < bucket.size(); ++q)
    if (!bucket[q].empty()) d[q] = 0.0;
  for (int j = 0; j < nx; ++j) {  // columns
    f.resize(static_cast<std::size_t>(ny));
    for (int i = 0; i < ny; ++i) f[static_cast<std::size_t>(i)] = d[static_cast<std::size_t>(i) * nx + j];
    edt1d(f, out);
    for (int i = 0; i < ny; ++i) d[static_cast<std::size_t>(i) * nx + j] = out[static_cast<std::size_t>(i)];
  }
  for (int i = 0; i < ny; ++i) {  // rows
    f.assign(d.begin() + static_cast<std::ptrdiff_t>(i) * nx, d.begin() + static_cast<std::ptrdiff_t>(i + 1) * nx);
    edt1d(f, out);
    std::copy(out.begin(), out.end(), d.begin() + static_cast<std::ptrdiff_t>(i) * nx);
  }
  return d;
}

// The nodes' values u minimizing Σ_data (B u − v)² + λ Σ (u_xx² + 2u_xy² +
// u_yy²) in node units, B bilinear at each datum (fractional row fi, column fj).
Result<VecX> solveMinimumCurvature(const std::vector<double>& fi, const std::vector<double>& fj,
                                   const std::vector<double>& v, int ny, int nx, double lam, double tolerance,
                                   const VecX* guess = nullptr) {
  const std::size_t nn = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx);
  // Every node couples to the nodes within two rows and columns: the
  // coefficients of A as 5 × 5 stencils, one per node (no triplets to sort).
  std::vector<double> st(nn * 25, 0.0);
  const auto node = [nx](int i, int j) { return static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + j; };
  auto add = [&](int i, int j, int r, int q, double x) {
    st[node(i, j) * 25 + static_cast<std::size_t>((r - i + 2) * 5 + (q - j + 2))] += x;
  };
  VecX rhs = VecX::Zero(static_cast<Eigen::Index>(nn));
  for (std::size_t k = 0; k < v.size(); ++k) {
    const int i = std::min(static_cast<int>(fi[k]), ny - 2), j = std::min(static_cast<int>(fj[k]), nx - 2);
    const double a = fi[k] - i, b = fj[k] - j;
    const int ri[4] = {i, i, i + 1, i + 1}, rj[4] = {j, j + 1, j, j + 1};
    const double w[4] = {(1 - a) * (1 - b), (1 - a) * b, a * (1 - b), a * b};
    for (int p = 0; p < 4; ++p) {
      rhs[static_cast<Eigen::Index>(node(ri[p], rj[p]))] += w[p] * v[k];
      for (int q = 0; q < 4; ++q) add(ri[p], rj[p], ri[q], rj[q], w[p] * w[q]);
    }
  }
  auto addSquare = [&](const int* ri, const int* rj, const double* cf, int n, double weight) {
    for (int p = 0; p < n; ++p)
      for (int q = 0; q < n; ++q) add(ri[p], rj[p], ri[q], rj[q], weight * cf[p] * cf[q]);
  };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      if (j > 0 && j < nx - 1) {  // u_xx
        const int ri[3] = {i, i, i}, rj[3] = {j - 1, j, j + 1};
        const double cf[3] = {1.0, -2.0, 1.0};
        addSquare(ri, rj, cf, 3, lam);
      }
      if (i > 0 && i < ny - 1) {  // u_yy
        const int ri[3] = {i - 1, i, i + 1}, rj[3] = {j, j, j};
        const double cf[3] = {1.0, -2.0, 1.0};
        addSquare(ri, rj, cf, 3, lam);
      }
      if (i < ny - 1 && j < nx - 1) {  // u_xy on the cell
        const int ri[4] = {i, i, i + 1, i + 1}, rj[4] = {j, j + 1, j, j + 1};
        const double cf[4] = {1.0, -1.0, -1.0, 1.0};
        addSquare(ri, rj, cf, 4, 2.0 * lam);
      }
    }
  // The lower triangle in compressed columns (column n holds rows m ≥ n,
  // written in ascending order).
  Eigen::SparseMatrix<double> A(static_cast<Eigen::Index>(nn), static_cast<Eigen::Index>(nn));
  A.reserve(static_cast<Eigen::Index>(nn * 13));
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const std::size_t n = node(i, j);
      A.startVec(static_cast<Eigen::Index>(n));
      for (int r = i; r <= std::min(ny - 1, i + 2); ++r)
        for (int q = std::max(0, j - 2); q <= std::min(nx - 1, j + 2); ++q) {
          if (r == i && q < j) continue;
          const double x = st[n * 25 + static_cast<std::size_t>((r - i + 2) * 5 + (q - j + 2))];
          if (x != 0.0) A.insertBack(static_cast<Eigen::Index>(node(r, q)), static_cast<Eigen::Index>(n)) = x;
        }
    }
  A.finalize();
  A.makeCompressed();
  std::vector<double>().swap(st);
  // Conjugate gradients preconditioned by an incomplete Cholesky factor
  // (Eigen): on a 301 × 301 grid about 110 iterations to a relative residual
  // of 1e-10, within 1e-3 nT of the exact solution and three times faster
  // than Eigen's sparse Cholesky factorization (measured by bench_grid).
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower,
                           Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>
      cg;
  cg.setTolerance(tolerance);
  cg.setMaxIterations(20000);
  cg.compute(A);
  if (cg.info() != Eigen::Success)
    return Error{"map grid: the minimum-curvature equations could not be preconditioned (" + std::to_string(ny) +
                 " × " + std::to_string(nx) + " nodes)"};
  VecX u = guess ? VecX(cg.solveWithGuess(rhs, *guess)) : VecX(cg.solve(rhs));
  if (cg.info() != Eigen::Success)
    return Error{"map grid: the minimum-curvature solve did not converge in " + std::to_string(cg.iterations()) +
                 " iterations (relative residual " + fmt(cg.error()) + ", " + std::to_string(ny) + " × " +
                 std::to_string(nx) + " nodes)"};
  return u;
}

double bilinear(const double* u, int ny, int nx, double fi, double fj) {
  const int i = std::min(static_cast<int>(fi), ny - 2), j = std::min(static_cast<int>(fj), nx - 2);
  const double a = fi - i, b = fj - j;
  const auto at = [&](int r, int q) { return u[static_cast<std::size_t>(r) * static_cast<std::size_t>(nx) + q]; };
  return (1 - a) * (1 - b) * at(i, j) + (1 - a) * b * at(i, j + 1) + a * (1 - b) * at(i + 1, j) +
         a * b * at(i + 1, j + 1);
}

// Distance of each node to the nearest datum [m]: the exact Euclidean
// distance transform to the nodes that hold data (Felzenszwalb &
// Huttenlocher 2012), refined near the data by the data themselves.
std::vector<double> nodeDistance(const std::vector<double>& fi, const std::vector<double>& fj, int ny, int nx,
                                 double cell_m) {
  const std::size_t nn = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx);
  const auto node = [nx](int i, int j) { return static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + j; };
  std::vector<std::vector<std::size_t>> bucket(nn);
  for (std::size_t k = 0; k < fi.size(); ++k)
    bucket[node(static_cast<int>(std::lround(fi[k])), static_cast<int>(std::lround(fj[k])))].push_back(k);
  std::vector<double> dist = squaredDistanceTransform(bucket, ny, nx);
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      double& dq = dist[node(i, j)];
      const double cells = std::sqrt(dq);
      if (cells > 3.0) {
        dq = cells * cell_m;
        continue;
      }
      const int ring = static_cast<int>(std::ceil(cells)) + 1;
      double best = std::numeric_limits<double>::infinity();
      for (int bi = std::max(0, i - ring); bi <= std::min(ny - 1, i + ring); ++bi)
        for (int bj = std::max(0, j - ring); bj <= std::min(nx - 1, j + ring); ++bj)
          for (std::size_t k : bucket[node(bi, bj)])
            best = std::min(best, (fi[k] - i) * (fi[k] - i) + (fj[k] - j) * (fj[k] - j));
      dq = std::sqrt(best) * cell_m;
    }
  return dist;
}

// 1 where a node lies between data: along at least one of the four axes
// through it (E-W, N-S and the diagonals), a node holding data lies within
// `reach` nodes on both sides.
std::vector<std::uint8_t> enclosedNodes(const std::vector<double>& fi, const std::vector<double>& fj, int ny, int nx,
                                        int reach) {
  const std::size_t nn = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx);
  std::vector<std::uint8_t> has(nn, 0), out(nn, 0);
  for (std::size_t k = 0; k < fi.size(); ++k)
    has[static_cast<std::size_t>(std::lround(fi[k])) * static_cast<std::size_t>(nx) +
        static_cast<std::size_t>(std::lround(fj[k]))] = 1;
  const int di[4] = {0, 1, 1, 1}, dj[4] = {1, 0, 1, -1};
  auto hit = [&](int i, int j, int si, int sj) {
    for (int s = 1; s <= reach; ++s) {
      const int r = i + s * si, q = j + s * sj;
      if (r < 0 || r >= ny || q < 0 || q >= nx) return false;
      if (has[static_cast<std::size_t>(r) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(q)]) return true;
    }
    return false;
  };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const std::size_t q = static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j);
      if (has[q]) {
        out[q] = 1;
        continue;
      }
      for (int a = 0; a < 4 && !out[q]; ++a)
        if (hit(i, j, di[a], dj[a]) && hit(i, j, -di[a], -dj[a])) out[q] = 1;
    }
  return out;
}

// RMS error of natural cubic splines through knots S apart along the lines,
// at every sample between two interior knots, binned by its distance to the
// nearer knot (16 bins up to S/2): the error of interpolating across lines S
// apart at that distance from a line, for an isotropic field.
std::vector<std::pair<double, double>> splineErrorByDistance(const SurveyData& d, const std::vector<Run>& runs,
                                                             const Plane& p, double S) {
  constexpr int kBins = 16;
  const std::vector<double> arc = arcLengths(d, runs, p);
  std::vector<double> sum(kBins, 0.0);
  std::vector<std::size_t> n(kBins, 0);
  for (const Run& r : runs) {
    const KnotSpline sp = knotSpline(d, arc, r, S);
    const auto& [knots, ks, kv, m] = sp;
    if (knots.size() < 4) continue;
    for (std::size_t q = 1; q + 2 < knots.size(); ++q)
      for (std::size_t i = knots[q] + 1; i < knots[q + 1]; ++i) {
        const double dist = std::min(arc[i] - ks[q], ks[q + 1] - arc[i]);
        const int b = std::min(kBins - 1, static_cast<int>(dist / (0.5 * S) * kBins));
        const double e = d.value_nT[i] - splineAt(ks, kv, m, q, arc[i]);
        sum[static_cast<std::size_t>(b)] += e * e;
        ++n[static_cast<std::size_t>(b)];
      }
  }
  std::vector<std::pair<double, double>> t;
  for (int b = 0; b < kBins; ++b)
    if (n[static_cast<std::size_t>(b)] >= 10)
      t.emplace_back((b + 0.5) * 0.5 * S / kBins,
                     std::sqrt(sum[static_cast<std::size_t>(b)] / static_cast<double>(n[static_cast<std::size_t>(b)])));
  return t;
}

double lookup(const std::vector<std::pair<double, double>>& t, double dist) {
  if (t.empty()) return 0.0;
  if (dist <= t.front().first) return t.front().second * dist / t.front().first;
  for (std::size_t k = 1; k < t.size(); ++k)
    if (dist <= t[k].first) {
      const double w = (dist - t[k - 1].first) / (t[k].first - t[k - 1].first);
      return t[k - 1].second + w * (t[k].second - t[k - 1].second);
    }
  return t.back().second;
}

}  // namespace

Result<Levelling> levelLines(const SurveyData& d) {
  if (auto r = checkSurvey(d); !r) return r.error();
  if (d.size() < 2) return Error{"survey: " + std::to_string(d.size()) + " samples: levelling needs two lines"};
  Levelling l;
  const std::vector<Run> runs = runsOf(d, l.lines);
  const std::size_t L = l.lines.size();
  if (L < 2) return Error{"survey: one line (" + fmt(l.lines.front(), 9) + "): levelling needs lines that cross"};
  const Plane p(centreLat(d), centreLon(d), meanAlt(d));
  const std::vector<Crossing> xs = findCrossings(d, runs, p);
  if (xs.empty())
    return Error{"survey: " + std::to_string(L) + " lines and no crossing: levelling needs tie lines across them"};
  l.crossings = xs.size();
  l.crossings_of.assign(L, 0);

  // Connected sets of lines (union-find), one gauge Σ o = 0 each.
  std::vector<int> parent(L);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[static_cast<std::size_t>(a)] != a)
      a = parent[static_cast<std::size_t>(a)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
    return a;
  };
  std::vector<Eigen::Triplet<double>> tr;
  VecX rhs = VecX::Zero(static_cast<Eigen::Index>(L));
  double before = 0.0;
  for (const Crossing& x : xs) {
    const double dv = x.va - x.vb;
    before += dv * dv;
    tr.emplace_back(x.a, x.a, 1.0);
    tr.emplace_back(x.b, x.b, 1.0);
    tr.emplace_back(x.a, x.b, -1.0);
    tr.emplace_back(x.b, x.a, -1.0);
    rhs[x.a] += dv;
    rhs[x.b] -= dv;
    ++l.crossings_of[static_cast<std::size_t>(x.a)];
    ++l.crossings_of[static_cast<std::size_t>(x.b)];
    parent[static_cast<std::size_t>(find(x.a))] = find(x.b);
  }
  std::unordered_map<int, std::vector<int>> sets;
  for (std::size_t i = 0; i < L; ++i) sets[find(static_cast<int>(i))].push_back(static_cast<int>(i));
  for (const auto& [root, members] : sets)
    for (int u : members)
      for (int w : members) tr.emplace_back(u, w, 1.0 / static_cast<double>(members.size()));
  Eigen::SparseMatrix<double> N(static_cast<Eigen::Index>(L), static_cast<Eigen::Index>(L));
  N.setFromTriplets(tr.begin(), tr.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(N);
  if (solver.info() != Eigen::Success) return Error{"levelling: the crossing equations could not be factorized"};
  const VecX o = solver.solve(rhs);
  l.offset_nT.assign(o.data(), o.data() + o.size());
  double after = 0.0;
  for (const Crossing& x : xs) {
    const double r = (x.va - o[x.a]) - (x.vb - o[x.b]);
    l.residual_nT.push_back(r);
    after += r * r;
  }
  l.rms_before_nT = std::sqrt(before / static_cast<double>(xs.size()));
  l.rms_after_nT = std::sqrt(after / static_cast<double>(xs.size()));
  return l;
}

void applyLevelling(SurveyData& d, const Levelling& l) {
  std::unordered_map<double, double> off;
  for (std::size_t i = 0; i < l.lines.size(); ++i) off[l.lines[i]] = l.offset_nT[i];
  for (std::size_t i = 0; i < d.size(); ++i) {
    const auto it = off.find(d.line[i]);
    if (it != off.end()) d.value_nT[i] -= it->second;
  }
}

Result<GridResult> gridSurvey(SurveyData d, const GridOptions& o) {
  if (!(o.cell_m > 0.0) || !std::isfinite(o.cell_m))
    return Error{"map grid: cell " + fmt(o.cell_m) + " m: must be a positive number of metres"};
  if (!(o.smoothing > 0.0) || !std::isfinite(o.smoothing))
    return Error{"map grid: smoothing " + fmt(o.smoothing) + ": must be > 0"};
  if (!(o.max_distance_m >= 0.0)) return Error{"map grid: max distance " + fmt(o.max_distance_m) + " m: must be >= 0"};
  if (auto r = checkSurvey(d); !r) return r.error();
  if (d.size() < 3) return Error{"map grid: " + std::to_string(d.size()) + " samples: at least 3 are needed"};
  GridReport rep;
  {
    std::vector<double> tmp;
    rep.lines = (runsOf(d, tmp), tmp.size());
  }
  if (o.level) {
    auto l = levelLines(d);
    if (!l) return l.error();
    applyLevelling(d, *l);
    const std::size_t C = l->crossings;
    // Degrees of freedom: crossings minus the offsets fitted.
    std::size_t used = 0;
    for (int n : l->crossings_of) used += n > 0 ? 1 : 0;
    const double dof = C > used ? static_cast<double>(C - used + 1) : 1.0;
    rep.crossing_sigma_nT = l->rms_after_nT * std::sqrt(static_cast<double>(C) / dof) / std::sqrt(2.0);
    rep.levelling = std::move(*l);
  }

  // The grid.
  GridRegion reg;
  if (o.region) {
    reg = *o.region;
    if (!(reg.lat_max_rad > reg.lat_min_rad) || !(reg.lon_max_rad > reg.lon_min_rad))
      return Error{"map grid: region lat " + fmt(reg.lat_min_rad * c::kRadToDeg) + ".." +
                   fmt(reg.lat_max_rad * c::kRadToDeg) + " deg, lon " + fmt(reg.lon_min_rad * c::kRadToDeg) + ".." +
                   fmt(reg.lon_max_rad * c::kRadToDeg) + " deg: the maximum must exceed the minimum"};
  } else {
    const auto [la0, la1] = std::minmax_element(d.lat_rad.begin(), d.lat_rad.end());
    const auto [lo0, lo1] = std::minmax_element(d.lon_rad.begin(), d.lon_rad.end());
    reg = {*la0, *la1, *lo0, *lo1};
  }
  const double alt = o.alt_m ? *o.alt_m : meanAlt(d);
  const double lat_c = 0.5 * (reg.lat_min_rad + reg.lat_max_rad);
  MapGrid g;
  g.alt_m = alt;
  g.dlat_rad = o.cell_m / geo::metresPerRadianLat(lat_c, alt);
  g.dlon_rad = o.cell_m / geo::metresPerRadianLon(lat_c, alt);
  g.lat0_rad = reg.lat_min_rad;
  g.lon0_rad = reg.lon_min_rad;
  // Whole cells over the region: the spacing is adjusted to fit it (as GMT
  // does by default), by at most half a cell over the region's width.
  const double fny = std::max(1.0, std::round((reg.lat_max_rad - reg.lat_min_rad) / g.dlat_rad)) + 1.0;
  const double fnx = std::max(1.0, std::round((reg.lon_max_rad - reg.lon_min_rad) / g.dlon_rad)) + 1.0;
  if (fny < 3.0 || fnx < 3.0)
    return Error{"map grid: the region is " + fmt(fny) + " × " + fmt(fnx) + " nodes of " + fmt(o.cell_m) +
                 " m: at least 3 × 3 are needed (a smaller --cell)"};
  constexpr double kMaxNodes = 4e6;  // the normal equations and their preconditioner: ~1 GB at this size
  if (fny * fnx > kMaxNodes)
    return Error{"map grid: " + fmt(fny) + " × " + fmt(fnx) + " nodes of " + fmt(o.cell_m) + " m: more than " +
                 fmt(kMaxNodes) + " nodes are not gridded in one solve (a larger --cell or a smaller region)"};
  g.ny = static_cast<int>(fny);
  g.nx = static_cast<int>(fnx);
  g.dlat_rad = (reg.lat_max_rad - reg.lat_min_rad) / (fny - 1.0);
  g.dlon_rad = (reg.lon_max_rad - reg.lon_min_rad) / (fnx - 1.0);
  const int ny = g.ny, nx = g.nx;
  const std::size_t nn = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx);

  // Data in grid coordinates (fractional row, column).
  std::vector<double> fi, fj, v, ln;
  double alt_ss = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double r = (d.lat_rad[k] - g.lat0_rad) / g.dlat_rad, q = (d.lon_rad[k] - g.lon0_rad) / g.dlon_rad;
    if (r < 0.0 || q < 0.0 || r > ny - 1 || q > nx - 1) {
      ++rep.samples_outside;
      continue;
    }
    fi.push_back(r);
    fj.push_back(q);
    v.push_back(d.value_nT[k]);
    ln.push_back(d.line[k]);
    alt_ss += (d.alt_m[k] - alt) * (d.alt_m[k] - alt);
  }
  rep.samples = v.size();
  if (rep.samples < 3)
    return Error{"map grid: " + std::to_string(rep.samples) + " of " + std::to_string(d.size()) +
                 " samples lie in the region: at least 3 are needed"};
  rep.altitude_spread_m = std::sqrt(alt_ss / static_cast<double>(rep.samples));

  auto solved = solveMinimumCurvature(fi, fj, v, ny, nx, o.smoothing, 1e-10);
  if (!solved) return solved.error();
  const VecX& u = *solved;
  g.values_nT.assign(u.data(), u.data() + u.size());

  double fit = 0.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double e = bilinear(u.data(), ny, nx, fi[k], fj[k]) - v[k];
    fit += e * e;
  }
  rep.fit_rms_nT = std::sqrt(fit / static_cast<double>(v.size()));

  std::vector<double> dist = nodeDistance(fi, fj, ny, nx, o.cell_m);

  // The masking distance.
  double max_d = o.max_distance_m;
  if (max_d == 0.0) {
    std::vector<double> in;
    for (double x : dist)
      if (std::isfinite(x)) in.push_back(x);
    if (!in.empty()) {
      const std::size_t q = std::min(in.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(in.size())));
      std::nth_element(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(q), in.end());
      max_d = 1.5 * in[q];
    }
    max_d = std::max(max_d, 2.0 * o.cell_m);
  }
  rep.max_distance_m = max_d;

  // σ per cell.
  std::vector<double> line_tmp;
  const std::vector<Run> runs = runsOf(d, line_tmp);
  const Plane p(lat_c, 0.5 * (reg.lon_min_rad + reg.lon_max_rad), alt);
  const std::vector<std::uint8_t> enclosed = enclosedNodes(fi, fj, ny, nx,
                                                           static_cast<int>(std::ceil(2.0 * max_d / o.cell_m)));
  // The line spacing s: twice the 99th percentile of the distance to the
  // data over the nodes between data (for lines s apart the distances spread
  // evenly over 0 .. s/2).
  {
    std::vector<double> in;
    for (std::size_t q = 0; q < nn; ++q)
      if (enclosed[q] && dist[q] <= max_d) in.push_back(dist[q]);
    if (!in.empty()) {
      const std::size_t q = std::min(in.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(in.size())));
      std::nth_element(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(q), in.end());
      rep.line_spacing_m = std::max(2.0 * in[q], 2.0 * o.cell_m);
    } else {
      rep.line_spacing_m = 2.0 * o.cell_m;
    }
  }
  const double S = rep.line_spacing_m;
  // Interpolation error e(d) at distance d from the nearest line: splines
  // across lines S apart (d ≤ S/2), beyond S/2 splines whose knots are 2d
  // apart, at their midpoints; minus the predicted sample's own noise (the
  // fit residual), which is not an error of the map.
  rep.interpolation_error = splineErrorByDistance(d, runs, p, S);
  const auto beyond = interpolationError(d, runs, p, 0.5 * S, 2.0 * std::max(max_d, S));
  for (const auto& x : beyond)
    if (x.first > 0.5 * S && (rep.interpolation_error.empty() || x.second > rep.interpolation_error.back().second))
      rep.interpolation_error.push_back(x);
  const double noise2 = rep.fit_rms_nT * rep.fit_rms_nT;
  auto interp2 = [&](const std::vector<std::pair<double, double>>& t, double dd) {
    const double e = lookup(t, dd);
    return std::max(0.0, e * e - noise2);
  };
  // e(d) from the lines alone misses what two dimensions add (an anomaly
  // elongated along the lines is filled in between them by a biharmonic
  // surface that sags): every other line is left out, the rest gridded again
  // and the left-out samples predicted; the ratio of those errors to the
  // 1-D errors for lines 2S apart at their distance d' scales e(d).
  {
    std::unordered_map<double, int> order;
    for (double x : line_tmp) order.emplace(x, static_cast<int>(order.size()));
    std::vector<double> hfi, hfj, hv;
    std::vector<std::size_t> left_out;
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (order[ln[k]] % 2 == 1) {
        left_out.push_back(k);
      } else {
        hfi.push_back(fi[k]);
        hfj.push_back(fj[k]);
        hv.push_back(v[k]);
      }
    }
    if (o.calibrate_sigma && left_out.size() >= 100 && hv.size() >= 100) {
      // A ratio of errors of several nT needs no more than 1e-6 (from the
      // full solution, a few tens of iterations).
      auto hu = solveMinimumCurvature(hfi, hfj, hv, ny, nx, o.smoothing, 1e-6, &u);
      if (!hu) return hu.error();
      const std::vector<double> hd = nodeDistance(hfi, hfj, ny, nx, o.cell_m);
      const auto wide = splineErrorByDistance(d, runs, p, 2.0 * S);
      double num = 0.0, den = 0.0;
      for (std::size_t k : left_out) {
        const double dk = bilinear(hd.data(), ny, nx, fi[k], fj[k]);
        if (!(dk >= 2.0 * o.cell_m) || !std::isfinite(dk)) continue;
        const double e = bilinear(hu->data(), ny, nx, fi[k], fj[k]) - v[k];
        num += std::max(0.0, e * e - noise2);
        den += interp2(wide, dk);
      }
      if (den > 0.0) rep.interpolation_scale = std::max(1.0, std::sqrt(num / den));
    }
  }
  g.sigma_nT.assign(nn, 0.0);
  g.mask.assign(nn, 1);
  for (std::size_t q = 0; q < nn; ++q) {
    const double k2 = rep.interpolation_scale * rep.interpolation_scale;
    g.sigma_nT[q] = std::sqrt(rep.crossing_sigma_nT * rep.crossing_sigma_nT +
                              k2 * interp2(rep.interpolation_error, dist[q]));
    if (!(dist[q] <= max_d)) {
      g.mask[q] = 0;
      ++rep.cells_masked;
    } else if (!enclosed[q] && dist[q] > 0.5 * o.cell_m) {
      g.mask[q] = 0;
      ++rep.cells_masked;
      ++rep.cells_outside_lines;
    }
  }
  rep.cells = nn;
  std::ostringstream info;
  info << "gridded by magvis map grid: minimum curvature, " << o.cell_m << " m cells, " << rep.samples << " samples on "
       << rep.lines << " lines" << (o.level ? ", tie-line levelled" : "");
  g.info = info.str();
  auto m = Map::create(std::move(g), "map grid");
  if (!m) return m.error();
  return GridResult{std::move(*m), std::move(rep)};
}

std::string text(const GridReport& r) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << "samples       " << r.samples << " on " << r.lines << " lines";
  if (r.samples_outside) s << " (" << r.samples_outside << " outside the region, not used)";
  s << "\n";
  if (r.levelling) {
    const Levelling& l = *r.levelling;
    double max_off = 0.0;
    for (double x : l.offset_nT) max_off = std::max(max_off, std::abs(x));
    s << "levelling     " << l.crossings << " crossings, difference RMS " << l.rms_before_nT << " nT before, "
      << l.rms_after_nT << " nT after; line offsets up to " << max_off << " nT\n";
    s << "line error    " << r.crossing_sigma_nT << " nT 1σ (crossing residuals)\n";
  } else {
    s << "levelling     none (--no-level)\n";
  }
  s << "fit           " << r.fit_rms_nT << " nT RMS at the data\n";
  s << "altitude      " << r.altitude_spread_m << " m RMS about the map's altitude\n";
  s << "interpolation";
  for (const auto& [dist, e] : r.interpolation_error)
    s << " " << std::setprecision(0) << dist << " m: " << std::setprecision(2) << e;
  s << " nT\n";
  s.precision(0);
  s << "cells         " << r.cells << ", " << r.cells_masked << " masked (farther than " << r.max_distance_m
    << " m from the data, or beyond the outermost data: " << r.cells_outside_lines << ")\n";
  return s.str();
}

}  // namespace magvis::mag
