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
#include "support/tl_flight.hpp"

using namespace magvis;

namespace {

int write(const std::string& path) {
  const test::TlFlight fl = test::tlFlight();
  const io::FlatColumns& f = fl.columns;
  const Eigen::Index nc = fl.calibration_rows, n = f.tt.size();
  if (auto r = io::writeFlatColumns(path, f); !r) {
    std::fprintf(stderr, "%s\n", r.error().message.c_str());
    return 1;
  }
  std::printf("calibration box 0:%.1f s, validation box %.1f:%.1f s\n", f.tt[nc - 1], f.tt[nc], f.tt[n - 1]);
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
