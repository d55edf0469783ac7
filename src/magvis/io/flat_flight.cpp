#include "magvis/io/flat_flight.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "magvis/core/partial_file.hpp"
#include "magvis/io/flat_table.hpp"

namespace magvis::io {

namespace {

std::string g(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

}  // namespace

const VecX& FlatColumns::operator[](const std::string& name) const {
  for (const auto& [n, v] : columns)
    if (n == name) return v;
  throw std::out_of_range("FlatColumns: no column '" + name + "' was read from " + path);
}

Result<FlatColumns> readFlatColumns(const std::string& path, const std::vector<std::string>& names) {
  auto t = FlatTable::open(path);
  if (!t) return t.error();
  FlatColumns out;
  out.path = path;
  if (!t->has("tt"))
    return Error{path + ": no " + columnWord(t->format()) + " 'tt' (time [s]): not a MagNav.jl/SGL flat flight"};
  auto tt = t->column("tt");
  if (!tt) return tt.error();
  out.tt = std::move(*tt);
  for (const std::string& n : names) {
    auto v = t->column(n);
    if (!v) return v.error();
    if (v->size() != out.tt.size())
      return Error{path + ": dataset '" + n + "' has " + std::to_string(v->size()) + " samples, 'tt' has " +
                   std::to_string(out.tt.size())};
    out.columns.emplace_back(n, std::move(*v));
  }
  return out;
}

FlatFormat flatFormatFor(const std::string& path) {
  const auto ends = [&](const char* e) {
    const std::size_t n = std::strlen(e);
    if (path.size() < n) return false;
    for (std::size_t i = 0; i < n; ++i)
      if (std::tolower(static_cast<unsigned char>(path[path.size() - n + i])) != e[i]) return false;
    return true;
  };
  if (ends(".csv")) return FlatFormat::kCsv;
  if (ends(".mat")) return FlatFormat::kMat5;
  return FlatFormat::kHdf5;
}

Result<void> writeFlatColumns(const std::string& path, const FlatColumns& fl, bool complete) {
  std::vector<std::pair<std::string, VecX>> cols;
  cols.reserve(fl.columns.size() + 1);
  cols.emplace_back("tt", fl.tt);
  for (const auto& c : fl.columns) cols.push_back(c);
  // The format from the final name; written under the partial one.
  PartialFile out(path);
  if (auto r = writeFlatTable(out.partialPath(), flatFormatFor(path), cols); !r) return r;
  if (!complete) {
    out.keep();
    return {};
  }
  return out.commit();
}

Result<TimeBase> timeBase(const VecX& tt, const std::string& where) {
  const Eigen::Index n = tt.size();
  if (n < 2) return Error{where + ": 'tt' has " + std::to_string(n) + " samples; a time base needs at least 2"};
  std::vector<double> steps(static_cast<std::size_t>(n - 1));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(std::abs(tt[i]) <= 1e9))
      return Error{where + ": tt[" + std::to_string(i) + "] is " + g(tt[i]) + ", not a time (finite, within ±1e9 s)"};
    if (i > 0) {
      const double d = tt[i] - tt[i - 1];
      if (!(d > 0.0))
        return Error{where + ": time does not increase at tt[" + std::to_string(i) + "] = " + g(tt[i]) + " (previous " +
                     g(tt[i - 1]) + ")"};
      steps[static_cast<std::size_t>(i - 1)] = d;
    }
  }
  std::vector<double> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  TimeBase b;
  b.period_s = sorted[sorted.size() / 2];
  b.rate_Hz = 1.0 / b.period_s;
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i] > 1.5 * b.period_s) {
      if (b.gaps == 0) b.first_gap_s = tt[static_cast<Eigen::Index>(i)];
      ++b.gaps;
    }
  return b;
}

Result<std::pair<Eigen::Index, Eigen::Index>> timeSegment(const VecX& tt, double t0, double t1,
                                                          const std::string& where) {
  if (!(t1 > t0)) return Error{where + ": segment " + g(t0) + ":" + g(t1) + " s is empty (end must exceed start)"};
  if (tt.size() == 0) return Error{where + ": no samples"};
  if (t0 < tt[0] || t1 > tt[tt.size() - 1])
    return Error{where + ": segment " + g(t0) + ":" + g(t1) + " s reaches outside the record (" + g(tt[0]) + " to " +
                 g(tt[tt.size() - 1]) + " s)"};
  const double* b = tt.data();
  const double* e = tt.data() + tt.size();
  const auto first = static_cast<Eigen::Index>(std::lower_bound(b, e, t0) - b);
  const auto last = static_cast<Eigen::Index>(std::upper_bound(b, e, t1) - b);
  if (last <= first) return Error{where + ": no samples in segment " + g(t0) + ":" + g(t1) + " s"};
  return std::make_pair(first, last);
}

}  // namespace magvis::io
