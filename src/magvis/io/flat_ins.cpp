#include "magvis/io/flat_ins.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flat_table.hpp"

namespace magvis::io {

namespace {

namespace c = magvis::constants;

constexpr double kMaxTime_s = 1e9;   // |tt| [s], as the magvis-flight reader takes
constexpr double kMaxRate_Hz = 1e4;  // the highest INS rate taken [Hz]

std::string g(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

// Largest |v| over the finite entries (NaN when none is finite).
double maxAbs(const VecX& v) {
  double m = std::nan("");
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i])) m = std::isfinite(m) ? std::max(m, std::abs(v[i])) : std::abs(v[i]);
  return m;
}

// Median |a − scale·b| over the rows where both are finite (NaN when none).
double medianDiff(const VecX& a, const VecX& b, double scale) {
  std::vector<double> d;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (std::isfinite(a[i]) && std::isfinite(b[i])) d.push_back(std::abs(a[i] - scale * b[i]));
  if (d.empty()) return std::nan("");
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

namespace {

// Central differences over a series with bad rows: `diff(i, a, b)` is the
// value at row i from its neighbours a and b, taken among the rows with a
// finite, increasing time for which `usable(i)` holds (one-sided at the
// ends), so one bad row does not spoil its neighbours. A usable row left out
// only for its time (a reversal) takes the value of the good row before it,
// so that it reaches the engine as what it is, a time reversal, not as a
// non-finite sample. Rows that are not usable get NaN.
template <class Usable, class Diff>
std::vector<Vec3> centralDifferences(const std::vector<double>& t, Usable usable, Diff diff) {
  const std::size_t n = t.size();
  std::vector<Vec3> out(n, Vec3::Constant(std::nan("")));
  std::vector<std::size_t> good;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(t[i]) && usable(i) && (good.empty() || t[i] > t[good.back()])) good.push_back(i);
  if (good.size() < 2) return out;
  for (std::size_t k = 0; k < good.size(); ++k)
    out[good[k]] = diff(good[k], good[k == 0 ? 0 : k - 1], good[k + 1 < good.size() ? k + 1 : k]);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (k + 1 < good.size() && good[k + 1] <= i) ++k;
    if (!out[i].allFinite() && std::isfinite(t[i]) && usable(i)) out[i] = out[good[k]];
  }
  return out;
}

}  // namespace

std::vector<Vec3> specificForceFromVelocity(const std::vector<double>& t, const std::vector<double>& lat_rad,
                                            const std::vector<double>& h_m, const std::vector<Vec3>& v_n) {
  return centralDifferences(
      t, [&](std::size_t i) { return std::isfinite(lat_rad[i]) && std::isfinite(h_m[i]) && v_n[i].allFinite(); },
      [&](std::size_t i, std::size_t a, std::size_t b) {
        const Vec3 dv = (v_n[b] - v_n[a]) / (t[b] - t[a]);
        const Vec3 w = 2.0 * geo::earthRateNed(lat_rad[i]) + geo::transportRateNed(lat_rad[i], h_m[i], v_n[i]);
        return Vec3(dv + w.cross(v_n[i]) - geo::gravityNed(lat_rad[i], h_m[i]));
      });
}

std::vector<Vec3> velocityFromPosition(const std::vector<double>& t, const std::vector<double>& lat_rad,
                                       const std::vector<double>& lon_rad, const std::vector<double>& h_m) {
  return centralDifferences(
      t, [&](std::size_t i) { return std::isfinite(lat_rad[i]) && std::isfinite(lon_rad[i]) && std::isfinite(h_m[i]); },
      [&](std::size_t i, std::size_t a, std::size_t b) {
        const double dt = t[b] - t[a];
        double dlon = lon_rad[b] - lon_rad[a];
        dlon -= 2.0 * c::kPi * std::round(dlon / (2.0 * c::kPi));  // across ±180°
        return Vec3((lat_rad[b] - lat_rad[a]) * geo::metresPerRadianLat(lat_rad[i], h_m[i]) / dt,
                    dlon * geo::metresPerRadianLon(lat_rad[i], h_m[i]) / dt, -(h_m[b] - h_m[a]) / dt);
      });
}

const char* describe(FlatInsConvention c) {
  switch (c) {
    case FlatInsConvention::kMagnavMinimal:
      return "MagNav.jl minimal layout (ins_lat/ins_lon in degrees, ins_vn/ins_ve/ins_vd)";
    case FlatInsConvention::kSgl: return "SGL layout (ins_lat/ins_lon in radians, ins_vn/ins_vw/ins_vu)";
  }
  return "?";
}

std::string whyNotAFlatInsFlight(const std::string& path) {
  auto f = FlatTable::open(path);
  if (!f) {
    const std::string& m = f.error().message;
    return m.compare(0, path.size() + 2, path + ": ") == 0 ? m.substr(path.size() + 2) : m;
  }
  const std::string what = columnWord(f->format());
  if (!f->has("tt")) return "no " + what + " 'tt' (time [s])";
  if (!f->has("ins_lat")) return "no " + what + " 'ins_lat' (the file has no INS solution)";
  return "";
}

bool isFlatInsFlight(const std::string& path) { return whyNotAFlatInsFlight(path).empty(); }

Result<FlatInsFlight> readFlatInsFlight(const std::string& path, const FlatInsOptions& o) {
  auto file = FlatTable::open(path);
  if (!file) return file.error();
  const auto has = [&](const std::string& n) { return file->has(n); };
  if (!has("tt"))
    return Error{path + ": no " + columnWord(file->format()) + " 'tt' (time [s]): not a MagNav.jl/SGL flat flight"};
  if (!has("ins_lat"))
    return Error{path + ": no dataset 'ins_lat': the file has no INS solution (open loop needs ins_lat, ins_lon, "
                        "ins_alt, ins_roll, ins_pitch, ins_yaw and the INS velocity)"};
  FlatInsFlight out;
  out.path = path;
  const bool sgl = has("ins_vw") || has("ins_vu");
  out.convention = sgl ? FlatInsConvention::kSgl : FlatInsConvention::kMagnavMinimal;
  const std::vector<std::string> vel = sgl ? std::vector<std::string>{"ins_vn", "ins_vw", "ins_vu"}
                                           : std::vector<std::string>{"ins_vn", "ins_ve", "ins_vd"};
  std::vector<std::string> names{"ins_lat", "ins_lon", "ins_alt", "ins_roll", "ins_pitch", "ins_yaw"};
  for (const std::string& n : names)
    if (!has(n)) return Error{path + ": no dataset '" + n + "' (" + describe(out.convention) + ")"};
  // The INS velocity: all three datasets, or (MagNav.jl's minimal layout) none,
  // then derived from the INS positions and times.
  const int vel_present = has(vel[0]) + has(vel[1]) + has(vel[2]);
  out.velocity_in_file = vel_present == 3;
  if (vel_present != 0 && vel_present != 3)
    for (const std::string& n : vel)
      if (!has(n))
        return Error{path + ": no dataset '" + n + "' while the file has the other INS velocity components (" +
                     describe(out.convention) + "; give all three, or none to derive them from the positions)"};
  if (out.velocity_in_file) names.insert(names.end(), vel.begin(), vel.end());
  // MagNav.jl's own INS time, when present, must be the file's time.
  const bool ins_tt = has("ins_tt");
  if (ins_tt) names.push_back("ins_tt");
  if (!has(o.mag)) return Error{path + ": no dataset '" + o.mag + "' (the compensated scalar magnetometer; --mag)"};
  names.push_back(o.mag);
  out.specific_force_in_file = has("ins_fn") && has("ins_fe") && has("ins_fd");
  if (out.specific_force_in_file) names.insert(names.end(), {"ins_fn", "ins_fe", "ins_fd"});
  for (const std::string* extra : {&o.core, &o.diurnal}) {
    if (extra->empty()) continue;
    if (!has(*extra)) return Error{path + ": no dataset '" + *extra + "'"};
    names.push_back(*extra);
  }
  const bool baro = !o.baro.empty() && has(o.baro);
  if (baro) names.push_back(o.baro);
  const bool truth = has("lat") && has("lon") && has("alt");
  if (truth) names.insert(names.end(), {"lat", "lon", "alt"});
  out.truth_has_velocity = truth && has("vn") && has("ve") && has("vd");
  if (out.truth_has_velocity) names.insert(names.end(), {"vn", "ve", "vd"});
  out.truth_has_attitude = truth && has("roll") && has("pitch") && has("yaw");
  if (out.truth_has_attitude) names.insert(names.end(), {"roll", "pitch", "yaw"});

  auto cols = readFlatColumns(path, names);
  if (!cols) return cols.error();
  const FlatColumns& f = *cols;
  const Eigen::Index n = f.tt.size();
  if (n < 2) return Error{path + ": 'tt' has " + std::to_string(n) + " samples; at least 2 are needed"};

  // Units of the INS latitude and longitude, checked against the convention
  // (and against the truth when the file has it).
  const VecX& lat = f["ins_lat"];
  const VecX& lon = f["ins_lon"];
  const double lat_max = maxAbs(lat), lon_max = maxAbs(lon);
  if (!std::isfinite(lat_max)) return Error{path + ": 'ins_lat' has no finite value"};
  const double to_rad = sgl ? 1.0 : c::kDegToRad;
  if (sgl && (lat_max > c::kPi / 2.0 || lon_max > c::kPi))
    return Error{
        path + ": 'ins_lat'/'ins_lon' reach " + g(lat_max) + "/" + g(lon_max) +
        ", outside the radian range of the SGL layout (ins_vw/ins_vu present); degrees are not accepted there"};
  if (!sgl && (lat_max > 90.0 || lon_max > 360.0))
    return Error{path + ": 'ins_lat'/'ins_lon' reach " + g(lat_max) + "/" + g(lon_max) + ", outside degrees"};
  if (truth) {
    const double same = medianDiff(lat, f["lat"], sgl ? c::kDegToRad : 1.0);  // in the convention's unit
    const double other = medianDiff(lat, f["lat"], sgl ? 1.0 : c::kDegToRad);
    const double tol = sgl ? 0.02 : 0.02 * c::kRadToDeg;  // ~130 km
    if (std::isfinite(same) && !(same < tol) && other < tol)
      return Error{path + ": 'ins_lat' agrees with 'lat' [deg] only if it is in " +
                   std::string(sgl ? "degrees" : "radians") + ", but " + describe(out.convention) + " has it in " +
                   (sgl ? "radians" : "degrees")};
    if (std::isfinite(same) && !(same < tol))
      return Error{path + ": 'ins_lat' differs from 'lat' by " + g(same) + (sgl ? " rad" : " deg") +
                   " (median): INS and truth do not describe the same flight"};
  }

  // Every time is one: a row without a time cannot be placed, so it is an
  // error, as in the magvis-flight reader (never rounded into a nanosecond time).
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(std::abs(f.tt[i]) <= kMaxTime_s))
      return Error{path + ": 'tt' row " + std::to_string(i) + ": " + g(f.tt[i]) +
                   " is not a time (finite seconds within ±1e+09 s)"};
  // Time base: the median positive step (single rows out of order or
  // duplicated stay in and are the engine's to count); a record that runs
  // backwards or never moves has none.
  if (f.tt[n - 1] < f.tt[0])
    return Error{path + ": 'tt' runs backwards, from " + g(f.tt[0]) + " s in row 0 to " + g(f.tt[n - 1]) +
                 " s in row " + std::to_string(n - 1) + " (the last): the rows are in reverse time order"};
  {
    std::vector<double> steps;
    for (Eigen::Index i = 1; i < n; ++i)
      if (f.tt[i] > f.tt[i - 1]) steps.push_back(f.tt[i] - f.tt[i - 1]);
    if (steps.empty())
      return Error{path + ": 'tt' never increases (" + g(f.tt[0]) + " s in row 0 and in row " + std::to_string(n - 1) +
                   ")"};
    std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
    out.period_s = steps[steps.size() / 2];
  }
  if (out.period_s * kMaxRate_Hz < 1.0 - 1e-9) {
    char rate[32];
    std::snprintf(rate, sizeof rate, "%.4g", 1.0 / out.period_s);
    return Error{path + ": 'tt': the INS period (the median time step) is " + g(out.period_s) + " s, a rate of " +
                 rate + " Hz; flat flights are taken up to " + g(kMaxRate_Hz) +
                 " Hz (the engine's delayed-fusion history is sized by the rate)"};
  }

  if (ins_tt) {
    const VecX& it = f["ins_tt"];
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(it[i] == f.tt[i]) && !(std::isnan(it[i]) && std::isnan(f.tt[i])))
        return Error{path + ": 'ins_tt' row " + std::to_string(i) + " is " + g(it[i]) + " s, 'tt' is " + g(f.tt[i]) +
                     " s: the INS and the magnetometer must share their times"};
  }

  const VecX& alt = f["ins_alt"];
  const VecX& roll = f["ins_roll"];
  const VecX& pitch = f["ins_pitch"];
  const VecX& yaw = f["ins_yaw"];
  out.ins.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    InsSolutionSample& s = out.ins[static_cast<std::size_t>(i)];
    s.t = Time::fromSeconds(f.tt[i]);  // checked above
    s.lat_rad = lat[i] * to_rad;
    s.lon_rad = lon[i] * to_rad;
    s.h_m = alt[i];
    if (out.velocity_in_file) {
      const double vn = f[vel[0]][i], v2 = f[vel[1]][i], v3 = f[vel[2]][i];
      s.v_eb_n = sgl ? Vec3(vn, -v2, -v3) : Vec3(vn, v2, v3);
    }
    s.q_n_b = Quat(geo::eulerToDcm(roll[i] * c::kDegToRad, pitch[i] * c::kDegToRad, yaw[i] * c::kDegToRad));
  }
  if (!out.velocity_in_file) {
    std::vector<double> t(static_cast<std::size_t>(n)), la(t.size()), lo(t.size()), h(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      t[i] = f.tt[static_cast<Eigen::Index>(i)];
      la[i] = out.ins[i].lat_rad;
      lo[i] = out.ins[i].lon_rad;
      h[i] = out.ins[i].h_m;
    }
    const std::vector<Vec3> v = velocityFromPosition(t, la, lo, h);
    for (std::size_t i = 0; i < t.size(); ++i) out.ins[i].v_eb_n = v[i];
  }
  if (out.specific_force_in_file) {
    for (Eigen::Index i = 0; i < n; ++i)
      out.ins[static_cast<std::size_t>(i)].f_ib_n = Vec3(f["ins_fn"][i], f["ins_fe"][i], f["ins_fd"][i]);
  } else {
    std::vector<double> t(static_cast<std::size_t>(n)), la(t.size()), h(t.size());
    std::vector<Vec3> v(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      t[i] = f.tt[static_cast<Eigen::Index>(i)];
      la[i] = out.ins[i].lat_rad;
      h[i] = out.ins[i].h_m;
      v[i] = out.ins[i].v_eb_n;
    }
    const std::vector<Vec3> fn = specificForceFromVelocity(t, la, h, v);
    for (std::size_t i = 0; i < t.size(); ++i) out.ins[i].f_ib_n = fn[i];
  }

  out.mag_nT = f[o.mag];
  if (!o.core.empty()) out.mag_nT -= f[o.core];
  if (!o.diurnal.empty()) out.mag_nT -= f[o.diurnal];
  if (baro) out.baro_m = f[o.baro];

  if (truth) {
    out.truth.resize(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      TruthSample& t = out.truth[static_cast<std::size_t>(i)];
      t.t = Time::fromSeconds(f.tt[i]);
      t.lat_rad = f["lat"][i] * c::kDegToRad;
      t.lon_rad = f["lon"][i] * c::kDegToRad;
      t.h_m = f["alt"][i];
      if (out.truth_has_velocity) t.v_eb_n = Vec3(f["vn"][i], f["ve"][i], f["vd"][i]);
      if (out.truth_has_attitude)
        t.q_n_b = Quat(
            geo::eulerToDcm(f["roll"][i] * c::kDegToRad, f["pitch"][i] * c::kDegToRad, f["yaw"][i] * c::kDegToRad));
    }
    if (!out.truth_has_velocity && out.truth_has_attitude) {
      // MagNav.jl's minimal layout has no truth velocity: derived from the
      // truth positions as the INS's is, so the NEES and the CRLB can use it.
      std::vector<double> t(out.truth.size()), la(t.size()), lo(t.size()), h(t.size());
      for (std::size_t i = 0; i < t.size(); ++i) {
        t[i] = out.truth[i].t.seconds();
        la[i] = out.truth[i].lat_rad;
        lo[i] = out.truth[i].lon_rad;
        h[i] = out.truth[i].h_m;
      }
      const std::vector<Vec3> v = velocityFromPosition(t, la, lo, h);
      for (std::size_t i = 0; i < t.size(); ++i) out.truth[i].v_eb_n = v[i];
      out.truth_has_velocity = true;
      out.truth_velocity_derived = true;
    }
    if (out.truth_has_velocity) {
      std::vector<double> t(out.truth.size()), la(t.size()), h(t.size());
      std::vector<Vec3> v(t.size());
      for (std::size_t i = 0; i < t.size(); ++i) {
        t[i] = out.truth[i].t.seconds();
        la[i] = out.truth[i].lat_rad;
        h[i] = out.truth[i].h_m;
        v[i] = out.truth[i].v_eb_n;
      }
      const std::vector<Vec3> fn = specificForceFromVelocity(t, la, h, v);
      for (std::size_t i = 0; i < t.size(); ++i)
        out.truth[i].f_ib_b = out.truth[i].q_n_b.toRotationMatrix().transpose() * fn[i];
    }
  }

  out.notes.push_back(std::string("convention: ") + describe(out.convention));
  if (!out.velocity_in_file)
    out.notes.push_back(
        std::string("INS velocity: derived from the INS positions by central differences in time (no ") + vel[0] + "/" +
        vel[1] + "/" + vel[2] + " in the file)");
  out.notes.push_back(out.specific_force_in_file ? "specific force: ins_fn, ins_fe, ins_fd"
                                                 : "specific force: from the INS velocity (no ins_fn/ins_fe/ins_fd)");
  std::string mag = "magnetometer: " + o.mag;
  if (!o.core.empty()) mag += " - " + o.core;
  if (!o.diurnal.empty()) mag += " - " + o.diurnal;
  out.notes.push_back(mag);
  out.notes.push_back(truth ? std::string("truth: lat, lon, alt") +
                                  (out.truth_velocity_derived ? ", velocity from the positions"
                                   : out.truth_has_velocity   ? ", vn, ve, vd"
                                                              : "") +
                                  (out.truth_has_attitude ? ", roll, pitch, yaw" : "")
                            : "truth: none (no lat/lon/alt)");
  return out;
}

}  // namespace magvis::io
