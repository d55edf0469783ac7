// `magvis compensate FLIGHT.h5 COEFFS.yaml -o OUT.h5`: applies Tolles-Lawson
// coefficients to a whole flight through the streaming compensator (the
// real-time code path), sample by sample.
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/io/tl_coefficients.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("compensate", msg); }

struct CompArgs {
  std::string flight, coeffs, out;
  std::string flux, scalar;  // empty: as in the coefficient file
};

// mag_1_uc -> mag_1 ; anything else unchanged.
std::string baseName(const std::string& scalar) {
  const std::string uc = "_uc";
  if (scalar.size() > uc.size() && scalar.compare(scalar.size() - uc.size(), uc.size(), uc) == 0)
    return scalar.substr(0, scalar.size() - uc.size());
  return scalar;
}

void run(const CompArgs& a) {
  auto c = io::readTlCoefficients(a.coeffs);
  if (!c) fail(c.error().message);
  const std::string flux = a.flux.empty() ? c->vector_sensor : a.flux;
  const std::string scalar = a.scalar.empty() ? c->scalar_sensor : a.scalar;
  const std::vector<std::string> names{flux + "_x", flux + "_y", flux + "_z", scalar};
  auto f = io::readMagnetometerColumns(a.flight, names[0].substr(0, names[0].size() - 2), names[3]);
  if (!f) fail(f.error().message);
  auto base = io::timeBase(f->tt, a.flight);
  if (!base) fail(base.error().message);
  if (std::abs(base->rate_Hz / c->rate_Hz - 1.0) > 5e-3)
    fail(a.flight + ": data rate " + std::to_string(base->rate_Hz) + " Hz differs from the " +
         std::to_string(c->rate_Hz) + " Hz of " + a.coeffs +
         " (the eddy-current terms use per-sample differences); resample or calibrate at this rate");

  auto comp = mag::TlCompensator::create(c->model, c->fit.coef, Time::fromSeconds(base->period_s), c->use_scalar_as_bt);
  if (!comp) fail(a.coeffs + ": " + comp.error().message);

  const VecX& x = (*f)[names[0]];
  const VecX& y = (*f)[names[1]];
  const VecX& z = (*f)[names[2]];
  const VecX& s = (*f)[names[3]];
  const Eigen::Index n = s.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  VecX out_c = VecX::Constant(n, nan), out_tl = VecX::Constant(n, nan);
  std::vector<Eigen::Index> accepted;
  accepted.reserve(static_cast<std::size_t>(n));
  std::size_t next = 0;
  auto take = [&](const std::optional<mag::TlOutput>& o) {
    if (!o) return;
    const Eigen::Index i = accepted[next++];
    out_c[i] = o->compensated_nT;
    out_tl[i] = o->aircraft_nT;
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::uint64_t before = comp->rejectedNonFinite() + comp->rejectedTimeReversal();
    const auto o = comp->push(Time::fromSeconds(f->tt[i]), Vec3(x[i], y[i], z[i]), s[i]);
    if (comp->rejectedNonFinite() + comp->rejectedTimeReversal() == before) accepted.push_back(i);
    take(o);
  }
  take(comp->flush());

  const std::string b = baseName(scalar);
  io::FlatColumns out;
  out.tt = f->tt;
  out.columns.emplace_back(scalar, s);
  out.columns.emplace_back(b + "_c", out_c);
  out.columns.emplace_back(b + "_tl", out_tl);
  if (auto r = io::writeFlatColumns(a.out, out); !r) fail(r.error().message);
  {
    // Provenance on the compensated dataset.
    auto h = io::H5File::open(a.out, io::H5File::Mode::kReadWrite);
    if (!h) fail(h.error().message);
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"source_file", a.flight},
                                     {"coefficients_file", a.coeffs},
                                     {"method", "Tolles-Lawson, magvis streaming compensator"}})
      if (auto r = h->writeStringAttribute("/" + b + "_c", key, value); !r) fail(r.error().message);
  }

  double sum = 0.0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t valid = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::isfinite(out_tl[i])) {
      ++valid;
      sum += out_tl[i];
      lo = std::min(lo, out_tl[i]);
      hi = std::max(hi, out_tl[i]);
    }
  std::printf("flight         %s: %lld samples at %.4g Hz\n", a.flight.c_str(), static_cast<long long>(n), base->rate_Hz);
  std::printf("coefficients   %s (%d terms, %s differences, latency %.3f s)\n", a.coeffs.c_str(),
              c->model.terms.columns(), mag::toString(c->model.derivative), comp->latency().seconds());
  std::printf("compensated    %zu samples\n", valid);
  std::printf("rejected       %llu non-finite, %llu time reversal (written as NaN)\n",
              static_cast<unsigned long long>(comp->rejectedNonFinite()),
              static_cast<unsigned long long>(comp->rejectedTimeReversal()));
  std::printf("restarts       %llu (time gaps longer than 1.5 samples)\n",
              static_cast<unsigned long long>(comp->restarts()));
  if (valid > 0)
    std::printf("aircraft field mean %.3f nT, range %.3f .. %.3f nT\n", sum / static_cast<double>(valid), lo, hi);
  std::printf("wrote %s: tt, %s, %s_c, %s_tl\n", a.out.c_str(), scalar.c_str(), b.c_str(), b.c_str());
}

}  // namespace

void addCompensate(CLI::App& app) {
  auto a = std::make_shared<CompArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compensate",
      "Apply Tolles-Lawson coefficients (from `magvis calibrate`) to a flight, sample by sample with the\n"
      "streaming compensator. Writes OUT.h5 with tt, the raw scalar, <base>_c = scalar - aircraft field and\n"
      "<base>_tl = aircraft field (<base> is the scalar name without _uc). Samples with NaN/Inf are written\n"
      "as NaN and counted; a time gap restarts the difference chain and is counted.");
  cmd->add_option("FLIGHT", a->flight, "Flight file (.h5: MagNav.jl/SGL flat layout, or magvis-flight from `magvis simulate`)")->required();
  cmd->add_option("COEFFS", a->coeffs, "Coefficient file (.yaml)")->required();
  cmd->add_option("-o,--output", a->out, "Output file (.h5)")->required();
  cmd->add_option("--flux", a->flux, "Vector magnetometer (default: the one in COEFFS)");
  cmd->add_option("--scalar", a->scalar, "Scalar magnetometer dataset (default: the one in COEFFS)");
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
