// `magvis calibrate FLIGHT.h5 --segment t0:t1 -o coeffs.yaml`: Tolles-Lawson
// calibration fit on a segment of a flight file (MagNav.jl/SGL flat layout).
#include <cstdio>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/session/compensation_tools.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

void run(const session::CalibrationRequest& a) {
  auto r = session::calibrateFlight(a);
  if (!r) app::fail("calibrate", r.error().message);
  std::fputs(session::text(*r).c_str(), stdout);
  for (const auto& w : r->file.fit.warnings) std::fprintf(stderr, "magvis calibrate: warning: %s\n", w.c_str());
  std::printf("wrote %s\n", a.out.c_str());
}

}  // namespace

void addCalibrate(CLI::App& app) {
  auto a = std::make_shared<session::CalibrationRequest>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Fit Tolles-Lawson aircraft compensation coefficients on a calibration segment of a flight.\n"
      "FLIGHT.h5 is in the MagNav.jl/SGL flat layout (tt, <flux>_x/_y/_z, <scalar>) or a magvis-flight file. The segment should be\n"
      "a calibration box (four headings with pitch, roll and yaw manoeuvres) at altitude over a quiet area.\n"
      "The fit band-passes A and the scalar (zero-phase Butterworth), trims the ends and solves the ridge\n"
      "problem by QR; it prints the fit statistics and writes a versioned coefficient file.\n"
      "On a magvis-flight file with a map (its /map or --map) it also measures the level: the median over the\n"
      "segment of the compensated scalar - main field - map at the truth positions. The band-passed fit cannot\n"
      "see this constant; `run --tl` and `serve --tl` start the magnetometer bias from it.");
  cmd->add_option("FLIGHT", a->flight,
                  "Flight file (.h5: MagNav.jl/SGL flat layout, or magvis-flight from `magvis simulate`)")
      ->required();
  cmd->add_option("--segment", a->segment, "Calibration segment t0:t1 [s, the file's tt]")->required();
  cmd->add_option("-o,--output", a->out, "Coefficient file to write (.yaml)")->required();
  cmd->add_option("--flux", a->flux, "Vector magnetometer: datasets <flux>_x, _y, _z [nT]")->capture_default_str();
  cmd->add_option("--scalar", a->scalar, "Scalar magnetometer dataset [nT]")->capture_default_str();
  cmd->add_option("--terms", a->terms, "Terms: permanent, induced|induced5|induced3, eddy|eddy8|eddy3, fdm, bias")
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
  cmd->add_option(
         "--derivative", a->derivative,
         "Fluxgate differences: central (MagNav.jl; streaming runs one sample behind) or backward (no latency)")
      ->capture_default_str();
  cmd->add_option("--total-field", a->total_field,
                  "Bt for the direction cosines: vector (|fluxgate|) or scalar (modified Tolles-Lawson)")
      ->capture_default_str();
  cmd->add_option("--bt-scale", a->bt_scale_nT, "Scale of the induced and eddy terms [nT]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--map", a->map, "Anomaly map for the level (magvis-flight files; default: the flight's /map)");
  cmd->add_option("--max-condition", a->max_condition,
                  "Warn when the condition number over the excitable terms exceeds this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([a] { run(*a); });
}

}  // namespace magvis::app
