// `magvis calibrate FLIGHT.h5 --segment t0:t1 -o coeffs.yaml`: Tolles-Lawson
// calibration fit on a segment of a flight file (MagNav.jl/SGL flat layout).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/tl_coefficients.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("calibrate", msg); }

std::string utcNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

struct CalArgs {
  std::string flight, out, segment;
  std::string flux = "flux_a";
  std::string scalar = "mag_1_uc";
  std::vector<std::string> terms{"permanent", "induced", "eddy"};
  std::string derivative = "central";
  std::string total_field = "vector";
  double lambda = mag::TlFitOptions{}.lambda;
  std::vector<double> band{0.1, 0.9};
  int poles = 4;
  int trim = 20;
  double bt_scale = 50000.0;
  double max_condition = mag::TlFitOptions{}.max_condition;
};

std::pair<double, double> parseSegment(const std::string& s) {
  const auto colon = s.find(':');
  if (colon == std::string::npos) fail("--segment '" + s + "': expected t0:t1 in seconds of the file's tt");
  try {
    std::size_t used0 = 0, used1 = 0;
    const std::string a = s.substr(0, colon), b = s.substr(colon + 1);
    const double t0 = std::stod(a, &used0), t1 = std::stod(b, &used1);
    if (used0 != a.size() || used1 != b.size()) throw std::invalid_argument("trailing text");
    return {t0, t1};
  } catch (const std::exception&) {
    fail("--segment '" + s + "': expected t0:t1 in seconds of the file's tt");
  }
}

void run(const CalArgs& a) {
  const auto [t0, t1] = parseSegment(a.segment);
  auto terms = mag::parseTlTerms(a.terms);
  if (!terms) fail("--terms: " + terms.error().message);
  auto derivative = mag::parseTlDerivative(a.derivative);
  if (!derivative) fail("--derivative: " + derivative.error().message);
  if (a.total_field != "vector" && a.total_field != "scalar")
    fail("--total-field '" + a.total_field + "': expected vector (|fluxgate|) or scalar (modified Tolles-Lawson)");

  const std::vector<std::string> names{a.flux + "_x", a.flux + "_y", a.flux + "_z", a.scalar};
  auto f = io::readMagnetometerColumns(a.flight, names[0].substr(0, names[0].size() - 2), names[3]);
  if (!f) fail(f.error().message);
  auto seg = io::timeSegment(f->tt, t0, t1, a.flight);
  if (!seg) fail(seg.error().message);
  const auto [first, last] = *seg;
  const Eigen::Index n = last - first;
  const VecX tt = f->tt.segment(first, n);
  auto base = io::timeBase(tt, a.flight + " (segment " + a.segment + ")");
  if (!base) fail(base.error().message);
  if (base->gaps > 0) {
    std::ostringstream m;
    m << a.flight << ": the segment " << a.segment << " s has " << base->gaps << " time gap(s) longer than 1.5 x "
      << base->period_s << " s (first after t = " << base->first_gap_s
      << " s); calibrate on a continuous segment";
    fail(m.str());
  }

  mag::TlFitOptions o;
  o.model.terms = *terms;
  o.model.derivative = *derivative;
  o.model.bt_scale_nT = a.bt_scale;
  o.band = mag::BandOptions{a.band[0], a.band[1], base->rate_Hz, a.poles};
  o.trim = a.trim;
  o.lambda = a.lambda;
  o.use_scalar_as_bt = a.total_field == "scalar";
  o.max_condition = a.max_condition;
  auto fit = mag::fitTollesLawson((*f)[names[0]].segment(first, n), (*f)[names[1]].segment(first, n),
                                  (*f)[names[2]].segment(first, n), (*f)[names[3]].segment(first, n), o);
  if (!fit) fail(a.flight + " (segment " + a.segment + "): " + fit.error().message);

  io::TlCoefficientFile c;
  c.created_utc = utcNow();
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
  c.fit = *fit;
  if (auto r = io::writeTlCoefficients(a.out, c); !r) fail(r.error().message);

  const char* band = fit->band_type == mag::BandType::kBandPass  ? "band-pass"
                     : fit->band_type == mag::BandType::kLowPass ? "low-pass"
                     : fit->band_type == mag::BandType::kHighPass ? "high-pass"
                                                                  : "no filter";
  std::printf("segment        %.3f .. %.3f s, %zu samples at %.4g Hz (%zu fitted after trimming %d at each end)\n",
              tt[0], tt[n - 1], fit->samples, base->rate_Hz, fit->samples_fitted, fit->band_type == mag::BandType::kAllPass ? 0 : o.trim);
  std::printf("sensors        vector %s, scalar %s, total field from the %s\n", a.flux.c_str(), a.scalar.c_str(),
              a.total_field.c_str());
  std::string tl;
  for (const auto& t : mag::tlTermNames(o.model.terms)) tl += (tl.empty() ? "" : ", ") + t;
  std::printf("model          %s (%d columns), %s differences, Bt_scale %.6g nT\n", tl.c_str(), o.model.terms.columns(),
              mag::toString(o.model.derivative), o.model.bt_scale_nT);
  std::printf("fit            %s %.4g..%.4g Hz (%d-pole Butterworth, zero phase), ridge lambda %.3g\n", band,
              o.band.pass1_Hz, o.band.pass2_Hz, o.band.poles, o.lambda);
  std::printf("condition      %.4g (excitable terms %.4g)\n", fit->condition_number, fit->condition_number_excited);
  std::printf("std before     %.4f nT (band-passed scalar)\n", fit->std_before_nT);
  std::printf("std after      %.4f nT (band-passed compensated scalar)\n", fit->std_after_nT);
  std::printf("improvement    %.2f\n", fit->improvement_ratio);
  for (const auto& w : fit->warnings) std::fprintf(stderr, "magvis calibrate: warning: %s\n", w.c_str());
  std::printf("wrote %s\n", a.out.c_str());
}

}  // namespace

void addCalibrate(CLI::App& app) {
  auto a = std::make_shared<CalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Fit Tolles-Lawson aircraft compensation coefficients on a calibration segment of a flight.\n"
      "FLIGHT.h5 is in the MagNav.jl/SGL flat layout (tt, <flux>_x/_y/_z, <scalar>) or a magvis-flight file. The segment should be\n"
      "a calibration box (four headings with pitch, roll and yaw manoeuvres) at altitude over a quiet area.\n"
      "The fit band-passes A and the scalar (zero-phase Butterworth), trims the ends and solves the ridge\n"
      "problem by QR; it prints the fit statistics and writes a versioned coefficient file.");
  cmd->add_option("FLIGHT", a->flight, "Flight file (.h5: MagNav.jl/SGL flat layout, or magvis-flight from `magvis simulate`)")->required();
  cmd->add_option("--segment", a->segment, "Calibration segment t0:t1 [s, the file's tt]")->required();
  cmd->add_option("-o,--output", a->out, "Coefficient file to write (.yaml)")->required();
  cmd->add_option("--flux", a->flux, "Vector magnetometer: datasets <flux>_x, _y, _z [nT]")->capture_default_str();
  cmd->add_option("--scalar", a->scalar, "Scalar magnetometer dataset [nT]")->capture_default_str();
  cmd->add_option("--terms", a->terms,
                  "Terms: permanent, induced|induced5|induced3, eddy|eddy8|eddy3, fdm, bias")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--lambda", a->lambda, "Ridge parameter on the band-passed A")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--band", a->band,
                  "Pass band pass1,pass2 [Hz]; a corner <= 0 or >= rate/2 is off (low-pass, high-pass, none)")
      ->delimiter(',')
      ->expected(2)
      ->capture_default_str();
  cmd->add_option("--poles", a->poles, "Butterworth order")->check(CLI::Range(1, 12))->capture_default_str();
  cmd->add_option("--trim", a->trim, "Samples dropped at each end after filtering")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--derivative", a->derivative,
                  "Fluxgate differences: central (MagNav.jl; streaming runs one sample behind) or backward (no latency)")
      ->capture_default_str();
  cmd->add_option("--total-field", a->total_field,
                  "Bt for the direction cosines: vector (|fluxgate|) or scalar (modified Tolles-Lawson)")
      ->capture_default_str();
  cmd->add_option("--bt-scale", a->bt_scale, "Scale of the induced and eddy terms [nT]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-condition", a->max_condition,
                  "Warn when the condition number over the excitable terms exceeds this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
