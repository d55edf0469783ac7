// Test fixture for the `magvis calibrate` / `magvis compensate` command-line
// tests.
//   tl_flight_fixture write FLIGHT.h5
//     A seeded calibration box (t = 0 .. T1) followed by a validation box, in the
//     MagNav.jl flat layout, with the true aircraft field in `truth_aircraft`
//     and one non-finite fluxgate sample in the validation part, 10 s after the
//     calibration box.
//   tl_flight_fixture check FLIGHT.h5 OUT.h5 TOL_nT
//     RMS about the mean of (OUT mag_1_tl − truth_aircraft) over the validation
//     box; prints "within tolerance" and exits 0 when ≤ TOL_nT and exactly one
//     sample is NaN.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

#include "magvis/io/flat_flight.hpp"
#include "magvis/sim/calibration_flight.hpp"

using namespace magvis;

namespace {

int write(const std::string& path) {
  const mag::MainField field = mag::MainField::dipoleFallback();
  const VecX coef = sim::exampleTlCoefficients();
  sim::CalibrationBoxOptions o;
  o.seed = 21;
  const auto cal = sim::simulateCalibrationFlight(o, field, mag::TlModel{}, coef);
  sim::CalibrationBoxOptions v = o;
  v.heading0_deg = 45.0;
  v.manoeuvre_period_s = 5.0;
  v.seed = 22;
  const auto val = sim::simulateCalibrationFlight(v, field, mag::TlModel{}, coef);
  const Eigen::Index nc = cal.t_s.size(), nv = val.t_s.size(), n = nc + nv;
  auto cat = [&](const VecX& a, const VecX& b) {
    VecX r(n);
    r << a, b;
    return r;
  };
  io::FlatColumns f;
  // 10 s without data between the boxes: the compensator must restart there.
  f.tt = cat(cal.t_s, (val.t_s.array() + cal.t_s[nc - 1] + 10.0).matrix());
  VecX fy = cat(cal.flux_y_nT, val.flux_y_nT);
  fy[nc + 500] = std::numeric_limits<double>::quiet_NaN();
  f.columns = {{"flux_a_x", cat(cal.flux_x_nT, val.flux_x_nT)},
               {"flux_a_y", fy},
               {"flux_a_z", cat(cal.flux_z_nT, val.flux_z_nT)},
               {"mag_1_uc", cat(cal.scalar_nT, val.scalar_nT)},
               {"lat", cat(cal.lat_rad, val.lat_rad) * (180.0 / M_PI)},
               {"lon", cat(cal.lon_rad, val.lon_rad) * (180.0 / M_PI)},
               {"alt", cat(cal.alt_m, val.alt_m)},
               {"truth_aircraft", cat(cal.aircraft_nT, val.aircraft_nT)}};
  if (auto r = io::writeFlatColumns(path, f); !r) {
    std::fprintf(stderr, "%s\n", r.error().message.c_str());
    return 1;
  }
  std::printf("calibration box 0:%.1f s, validation box %.1f:%.1f s\n", cal.t_s[nc - 1], f.tt[nc], f.tt[n - 1]);
  return 0;
}

int check(const std::string& flight, const std::string& out, double tol) {
  auto truth = io::readFlatColumns(flight, {"truth_aircraft", "mag_1_uc"});
  if (!truth) {
    std::fprintf(stderr, "%s\n", truth.error().message.c_str());
    return 1;
  }
  auto comp = io::readFlatColumns(out, {"mag_1_tl", "mag_1_c"});
  if (!truth || !comp) {
    std::fprintf(stderr, "%s\n", (!truth ? truth.error() : comp.error()).message.c_str());
    return 1;
  }
  const VecX& t = (*truth)["truth_aircraft"];
  const VecX& e = (*comp)["mag_1_tl"];
  // The validation box starts after the 10 s gap.
  Eigen::Index first = 1;
  while (first < t.size() && truth->tt[first] - truth->tt[first - 1] < 5.0) ++first;
  const Eigen::Index n = t.size();
  double sum = 0.0, sum2 = 0.0;
  int k = 0, nan = 0;
  for (Eigen::Index i = first; i < n; ++i) {
    if (!std::isfinite(e[i])) {
      ++nan;
      continue;
    }
    const double d = e[i] - t[i];
    sum += d;
    sum2 += d * d;
    ++k;
  }
  const double mean = sum / k, rms = std::sqrt(sum2 / k - mean * mean);
  const bool ok = rms <= tol && nan == 1;
  std::printf("validation: %d samples, %d NaN, aircraft field RMS %.4f nT about an offset of %.3f nT: %s\n", k, nan,
              rms, mean, ok ? "within tolerance" : "OUT OF TOLERANCE");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "write") return write(argv[2]);
  if (argc == 5 && std::string(argv[1]) == "check") return check(argv[2], argv[3], std::atof(argv[4]));
  std::fprintf(stderr, "usage: tl_flight_fixture write FLIGHT.h5 | check FLIGHT.h5 OUT.h5 TOL_nT\n");
  return 2;
}
