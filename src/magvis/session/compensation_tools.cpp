#include "magvis/session/compensation_tools.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "magvis/engine/calibration.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/session/flight_setup.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

namespace {

std::string utcNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

// mag_1_uc -> mag_1 ; anything else unchanged.
std::string baseName(const std::string& scalar) {
  const std::string uc = "_uc";
  if (scalar.size() > uc.size() && scalar.compare(scalar.size() - uc.size(), uc.size(), uc) == 0)
    return scalar.substr(0, scalar.size() - uc.size());
  return scalar;
}

const char* bandName(mag::BandType t) {
  return t == mag::BandType::kBandPass   ? "band-pass"
         : t == mag::BandType::kLowPass  ? "low-pass"
         : t == mag::BandType::kHighPass ? "high-pass"
                                         : "no filter";
}

// Refuses an output that is one of the inputs under any name (a link, ./):
// writing it would destroy the input before it is read.
Result<void> notAnInput(const std::string& out, std::initializer_list<std::pair<const char*, std::string>> inputs) {
  for (const auto& [what, path] : inputs) {
    std::error_code ec;
    if (std::filesystem::equivalent(out, path, ec) && !ec)
      return Error{"-o " + out + " is the " + what + " " + path + ": refusing to write over an input"};
  }
  return {};
}

}  // namespace

Result<std::pair<double, double>> parseSegment(const std::string& s) {
  const Error bad{"--segment '" + s + "': expected t0:t1 in seconds of the file's tt"};
  const auto colon = s.find(':');
  if (colon == std::string::npos) return bad;
  try {
    std::size_t used0 = 0, used1 = 0;
    const std::string a = s.substr(0, colon), b = s.substr(colon + 1);
    const double t0 = std::stod(a, &used0), t1 = std::stod(b, &used1);
    if (used0 != a.size() || used1 != b.size()) return bad;
    return std::pair<double, double>{t0, t1};
  } catch (const std::exception&) {
    return bad;
  }
}

// ---- calibrate ------------------------------------------------------------------

namespace {

// The truth positions of a magvis-flight file at times `tt` (ascending),
// linearly interpolated between the /truth rows around each (the nearest row
// outside the truth's span). Streams /truth a block at a time.
Result<std::vector<geo::Lla>> truthPositionsAt(const std::string& flight, const VecX& tt) {
  auto f = io::H5File::open(flight);
  if (!f) return f.error();
  auto rows = io::H5RowReader::open(*f, "/truth");
  if (!rows) return rows.error();
  if (rows->columns() < 4 || rows->rows() == 0)
    return Error{flight + ": dataset '/truth' has no t_s lat_rad lon_rad h_m rows"};
  const std::size_t cols = rows->columns(), block = 65536;
  std::vector<geo::Lla> out;
  out.reserve(static_cast<std::size_t>(tt.size()));
  std::vector<double> buf;
  double prev[4] = {0, 0, 0, 0};
  bool have_prev = false;
  Eigen::Index i = 0;
  for (std::size_t first = 0; first < rows->rows() && i < tt.size(); first += block) {
    const std::size_t count = std::min(block, rows->rows() - first);
    if (auto r = rows->read(first, count, buf); !r) return r.error();
    for (std::size_t k = 0; k < count && i < tt.size(); ++k) {
      const double* row = &buf[k * cols];
      while (i < tt.size() && tt[i] <= row[0]) {
        if (!have_prev || row[0] <= prev[0]) {
          out.push_back(geo::Lla{row[1], row[2], row[3]});
        } else {
          const double w = (tt[i] - prev[0]) / (row[0] - prev[0]);
          out.push_back(geo::Lla{prev[1] + w * (row[1] - prev[1]), prev[2] + w * (row[2] - prev[2]),
                                 prev[3] + w * (row[3] - prev[3])});
        }
        ++i;
      }
      std::copy(row, row + 4, prev);
      have_prev = true;
    }
  }
  while (i < tt.size()) {  // after the last truth row
    out.push_back(geo::Lla{prev[1], prev[2], prev[3]});
    ++i;
  }
  return out;
}

}  // namespace

Result<std::variant<config::TlLevel, std::string>> measureLevel(const std::string& flight, const std::string& map,
                                                                const VecX& tt, const VecX& compensated_nT) {
  using Out = std::variant<config::TlLevel, std::string>;
  {
    auto f = io::H5File::open(flight);
    if (!f) return f.error();
    auto fmt = f->readStringAttribute("/", "format");
    if (!fmt || *fmt != io::kFlightFormat) {
      if (!map.empty()) return Error{"--map " + map + ": the level is measured on magvis-flight files only"};
      return Out{std::string("not a magvis-flight file (its positions, date and map give the level)")};
    }
    if (map.empty() && !f->has("/map")) return Out{std::string("no map (the flight has no /map; give --map)")};
  }
  auto setup = setUpFlight({flight, map, "", ""});
  if (!setup) return setup.error();
  auto p = truthPositionsAt(flight, tt);
  if (!p) return p.error();
  const engine::LevelOffset lv = engine::levelOffset(compensated_nT, *p, *setup->field, setup->scenario.year,
                                                     *setup->maps);
  if (lv.samples == 0) return Out{std::string("no sample of the segment is on the map ") + setup->map_source};
  return Out{config::TlLevel{lv.offset_nT, lv.samples, setup->map_source}};
}

Result<CalibrationReport> calibrateFlight(const CalibrationRequest& a) {
  if (auto r = notAnInput(a.out, {{"flight", a.flight}}); !r) return r.error();
  auto segment = parseSegment(a.segment);
  if (!segment) return segment.error();
  const auto [t0, t1] = *segment;
  auto terms = mag::parseTlTerms(a.terms);
  if (!terms) return Error{"--terms: " + terms.error().message};
  auto derivative = mag::parseTlDerivative(a.derivative);
  if (!derivative) return Error{"--derivative: " + derivative.error().message};
  if (a.total_field != "vector" && a.total_field != "scalar")
    return Error{"--total-field '" + a.total_field +
                 "': expected vector (|fluxgate|) or scalar (modified Tolles-Lawson)"};
  if (a.band.size() != 2) return Error{"--band: expected 2 corners, got " + std::to_string(a.band.size())};

  const std::string x = a.flux + "_x", y = a.flux + "_y", z = a.flux + "_z";
  auto f = io::readMagnetometerColumns(a.flight, a.flux, a.scalar);
  if (!f) return f.error();
  auto seg = io::timeSegment(f->tt, t0, t1, a.flight);
  if (!seg) return seg.error();
  const auto [first, last] = *seg;
  const Eigen::Index n = last - first;
  const VecX tt = f->tt.segment(first, n);
  const std::string where = a.flight + " (segment " + a.segment + ")";
  auto base = io::timeBase(tt, where);
  if (!base) return base.error();
  if (base->gaps > 0) {
    std::ostringstream m;
    m << a.flight << ": the segment " << a.segment << " s has " << base->gaps << " time gap(s) longer than 1.5 x "
      << base->period_s << " s (first after t = " << base->first_gap_s << " s); calibrate on a continuous segment";
    return Error{m.str()};
  }

  mag::TlFitOptions o;
  o.model.terms = *terms;
  o.model.derivative = *derivative;
  o.model.bt_scale_nT = a.bt_scale_nT;
  o.band = mag::BandOptions{a.band[0], a.band[1], base->rate_Hz, a.poles};
  o.trim = a.trim;
  o.lambda = a.lambda;
  o.use_scalar_as_bt = a.total_field == "scalar";
  o.max_condition = a.max_condition;
  auto fit = mag::fitTollesLawson((*f)[x].segment(first, n), (*f)[y].segment(first, n), (*f)[z].segment(first, n),
                                  (*f)[a.scalar].segment(first, n), o);
  if (!fit) return Error{where + ": " + fit.error().message};

  CalibrationReport r;
  r.out = a.out;
  r.total_field = a.total_field;
  config::TlCoefficientFile& c = r.file;
  c.created_utc = a.created_utc.empty() ? utcNow() : a.created_utc;
  c.source_file = a.flight;
  c.segment_start_s = tt[0];
  c.segment_end_s = tt[n - 1];
  c.vector_sensor = a.flux;
  c.scalar_sensor = a.scalar;
  c.use_scalar_as_bt = o.use_scalar_as_bt;
  c.model = o.model;
  c.rate_Hz = base->rate_Hz;
  c.lambda = o.lambda;
  c.band = o.band;
  c.trim = o.trim;
  c.fit = std::move(*fit);
  const VecX compensated = (*f)[a.scalar].segment(first, n) -
                           mag::tlAircraftField((*f)[x].segment(first, n), (*f)[y].segment(first, n),
                                                (*f)[z].segment(first, n), (*f)[a.scalar].segment(first, n), o.model,
                                                o.use_scalar_as_bt, c.fit.coef);
  auto level = measureLevel(a.flight, a.map, tt, compensated);
  if (!level) return level.error();
  if (level->index() == 0) {
    c.level = std::get<config::TlLevel>(*level);
  } else {
    r.level_missing = std::get<std::string>(*level);
  }
  if (auto w = config::writeTlCoefficients(a.out, c); !w) return w.error();
  return r;
}

std::string text(const CalibrationReport& r) {
  const config::TlCoefficientFile& c = r.file;
  const mag::TlFit& fit = c.fit;
  std::string tl;
  for (const auto& t : mag::tlTermNames(c.model.terms)) tl += (tl.empty() ? "" : ", ") + t;
  return format("segment        %.3f .. %.3f s, %zu samples at %.4g Hz (%zu fitted after trimming %d at each end)\n",
                c.segment_start_s, c.segment_end_s, fit.samples, c.rate_Hz, fit.samples_fitted,
                fit.band_type == mag::BandType::kAllPass ? 0 : c.trim) +
         format("sensors        vector %s, scalar %s, total field from the %s\n", c.vector_sensor.c_str(),
                c.scalar_sensor.c_str(), r.total_field.c_str()) +
         format("model          %s (%d columns), %s differences, Bt_scale %.6g nT\n", tl.c_str(),
                c.model.terms.columns(), mag::toString(c.model.derivative), c.model.bt_scale_nT) +
         format("fit            %s %.4g..%.4g Hz (%d-pole Butterworth, zero phase), ridge lambda %.3g\n",
                bandName(fit.band_type), c.band.pass1_Hz, c.band.pass2_Hz, c.band.poles, c.lambda) +
         format("condition      %.4g (excitable terms %.4g)\n", fit.condition_number, fit.condition_number_excited) +
         format("std before     %.4f nT (band-passed scalar)\n", fit.std_before_nT) +
         format("std after      %.4f nT (band-passed compensated scalar)\n", fit.std_after_nT) +
         format("improvement    %.2f\n", fit.improvement_ratio) +
         (c.level ? format("level          %.3f nT (median of compensated - main field - map over %llu samples; "
                           "map %s)\n",
                           c.level->offset_nT, static_cast<unsigned long long>(c.level->samples), c.level->map.c_str())
                  : format("level          not measured: %s\n", r.level_missing.c_str()));
}

// ---- compensate -----------------------------------------------------------------

Result<CompensatedSeries> compensateSeries(const config::TlCoefficientFile& c, double period_s, const VecX& tt,
                                           const VecX& x, const VecX& y, const VecX& z, const VecX& s) {
  const Eigen::Index n = s.size();
  if (tt.size() != n || x.size() != n || y.size() != n || z.size() != n)
    return Error{"compensateSeries: the time, fluxgate and scalar series differ in length"};
  for (Eigen::Index i = 0; i < n; ++i)
    if (!Time::tryFromSeconds(tt[i]))
      return Error{"compensateSeries: tt[" + std::to_string(i) + "] = " + std::to_string(tt[i]) + " is not a time"};
  if (!Time::tryFromSeconds(period_s) || !(period_s > 0.0))
    return Error{"compensateSeries: period " + std::to_string(period_s) + " s is not a positive time"};
  auto comp = mag::TlCompensator::create(c.model, c.fit.coef, Time::fromSeconds(period_s), c.use_scalar_as_bt);
  if (!comp) return comp.error();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CompensatedSeries out;
  out.compensated_nT = VecX::Constant(n, nan);
  out.aircraft_nT = VecX::Constant(n, nan);
  // Outputs come in the order of the accepted samples (one behind under central differences).
  std::vector<Eigen::Index> accepted;
  accepted.reserve(static_cast<std::size_t>(n));
  std::size_t next = 0;
  auto take = [&](const std::optional<mag::TlOutput>& o) {
    if (!o) return;
    const Eigen::Index i = accepted[next++];
    out.compensated_nT[i] = o->compensated_nT;
    out.aircraft_nT[i] = o->aircraft_nT;
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::uint64_t before = comp->rejectedNonFinite() + comp->rejectedTimeReversal();
    const auto o = comp->push(Time::fromSeconds(tt[i]), Vec3(x[i], y[i], z[i]), s[i]);
    if (comp->rejectedNonFinite() + comp->rejectedTimeReversal() == before) accepted.push_back(i);
    take(o);
  }
  take(comp->flush());
  out.rejected_non_finite = comp->rejectedNonFinite();
  out.rejected_time_reversal = comp->rejectedTimeReversal();
  out.restarts = comp->restarts();
  out.latency_s = comp->latency().seconds();
  return out;
}

Result<CompensationReport> compensateFlight(const CompensationRequest& a) {
  if (auto r = notAnInput(a.out, {{"flight", a.flight}, {"coefficient file", a.coeffs}}); !r) return r.error();
  auto c = config::readTlCoefficients(a.coeffs);
  if (!c) return c.error();
  CompensationReport r;
  r.flight = a.flight;
  r.coeffs = a.coeffs;
  r.out = a.out;
  const std::string flux = a.flux.empty() ? c->vector_sensor : a.flux;
  r.scalar = a.scalar.empty() ? c->scalar_sensor : a.scalar;
  r.base = baseName(r.scalar);
  auto f = io::readMagnetometerColumns(a.flight, flux, r.scalar);
  if (!f) return f.error();
  auto base = io::timeBase(f->tt, a.flight);
  if (!base) return base.error();
  if (std::abs(base->rate_Hz / c->rate_Hz - 1.0) > 5e-3)
    return Error{a.flight + ": data rate " + std::to_string(base->rate_Hz) + " Hz differs from the " +
                 std::to_string(c->rate_Hz) + " Hz of " + a.coeffs +
                 " (the eddy-current terms use per-sample differences); resample or calibrate at this rate"};
  const VecX& s = (*f)[r.scalar];
  auto series = compensateSeries(*c, base->period_s, f->tt, (*f)[flux + "_x"], (*f)[flux + "_y"], (*f)[flux + "_z"], s);
  if (!series) return Error{a.coeffs + ": " + series.error().message};
  r.series = std::move(*series);

  io::FlatColumns out;
  out.tt = f->tt;
  out.columns.emplace_back(r.scalar, s);
  out.columns.emplace_back(r.base + "_c", r.series.compensated_nT);
  out.columns.emplace_back(r.base + "_tl", r.series.aircraft_nT);
  if (auto w = io::writeFlatColumns(a.out, out); !w) return w.error();
  {
    // Provenance on the compensated dataset.
    auto h = io::H5File::open(a.out, io::H5File::Mode::kReadWrite);
    if (!h) return h.error();
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"source_file", a.flight},
                                     {"coefficients_file", a.coeffs},
                                     {"method", "Tolles-Lawson, magvis streaming compensator"}})
      if (auto w = h->writeStringAttribute("/" + r.base + "_c", key, value); !w) return w.error();
  }

  r.samples = static_cast<long long>(s.size());
  r.rate_Hz = base->rate_Hz;
  r.terms = c->model.terms.columns();
  r.derivative = c->model.derivative;
  double sum = 0.0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : r.series.aircraft_nT)
    if (std::isfinite(v)) {
      ++r.valid;
      sum += v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  r.aircraft_mean_nT = r.valid > 0 ? sum / static_cast<double>(r.valid) : 0.0;
  r.aircraft_min_nT = lo;
  r.aircraft_max_nT = hi;
  return r;
}

std::string text(const CompensationReport& r) {
  const CompensatedSeries& s = r.series;
  std::string t = format("flight         %s: %lld samples at %.4g Hz\n", r.flight.c_str(), r.samples, r.rate_Hz) +
                  format("coefficients   %s (%d terms, %s differences, latency %.3f s)\n", r.coeffs.c_str(), r.terms,
                         mag::toString(r.derivative), s.latency_s) +
                  format("compensated    %zu samples\n", r.valid) +
                  format("rejected       %llu non-finite, %llu time reversal (written as NaN)\n",
                         static_cast<unsigned long long>(s.rejected_non_finite),
                         static_cast<unsigned long long>(s.rejected_time_reversal)) +
                  format("restarts       %llu (time gaps longer than 1.5 samples)\n",
                         static_cast<unsigned long long>(s.restarts));
  if (r.valid > 0)
    t += format("aircraft field mean %.3f nT, range %.3f .. %.3f nT\n", r.aircraft_mean_nT, r.aircraft_min_nT,
                r.aircraft_max_nT);
  return t + format("wrote %s: tt, %s, %s_c, %s_tl\n", r.out.c_str(), r.scalar.c_str(), r.base.c_str(), r.base.c_str());
}

}  // namespace magvis::session
