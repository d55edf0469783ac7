// `magvis ins-demo`: free-inertial drift against truth on two simulated
// flights (1 h stationary, 10 min of 2 g turns and a climb).
#include <cstdio>
#include <map>
#include <string>

#include "magvis/core/constants.hpp"
#include "magvis/sim/free_inertial.hpp"
#include "magvis/sim/profiles.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

struct InsDemoArgs {
  std::string imu = "perfect";
  std::uint64_t seed = 1;
  double rate_hz = 100.0;
  double lat_deg = 45.0;
  double report_s = 600.0;
};

void runOne(const char* title, const sim::FlightProfile& profile, sim::FreeInertialOptions o, double report_s) {
  std::printf("\n%s (%.0f s, IMU %.0f Hz)\n", title, profile.duration_s(), 1.0 / o.imu_dt.seconds());
  std::printf("%9s %12s %12s %12s %12s\n", "t [s]", "horiz [m]", "down [m]", "|dv| [m/s]", "tilt [mrad]");
  const auto every = Time::fromSeconds(report_s);
  const auto final_err = sim::runFreeInertial(
      profile, o, [&](const ins::NavState& truth, const ins::NavState& est, const Vec3&) {
        if (truth.t.nanoseconds() % every.nanoseconds() != 0) return;
        const auto e = ins::navError(truth, est);
        std::printf("%9.0f %12.3f %12.3f %12.4f %12.4f\n", truth.t.seconds(), e.horizontal(), e.dp_n.z(), e.dv_n.norm(),
                    e.psi.norm() * 1e3);
      });
  std::printf("final: horizontal %.3f m, down %.3f m\n", final_err.horizontal(), final_err.dp_n.z());
}

}  // namespace

void addInsDemo(CLI::App& app) {
  auto args = std::make_shared<InsDemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "ins-demo", "Free-inertial drift against truth: a 1-hour stationary run and a 10-minute run of 2 g\n"
                  "coordinated turns and a climb, IMU synthesized exactly from the kinematics.\n"
                  "The vertical channel of a free INS is unstable; it is reported as is.");
  const std::map<std::string, ins::ImuErrorModel (*)()> grades = {{"perfect", ins::perfect},
                                                                  {"navigation", ins::navigation},
                                                                  {"tactical", ins::tactical},
                                                                  {"consumer", ins::consumerMems}};
  cmd->add_option("--imu", args->imu, "IMU error grade: perfect, navigation, tactical, consumer")
      ->check(CLI::IsMember({"perfect", "navigation", "tactical", "consumer"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the IMU error simulation")->capture_default_str();
  cmd->add_option("--rate", args->rate_hz, "IMU rate [Hz]")->check(CLI::Range(10.0, 2000.0))->capture_default_str();
  cmd->add_option("--lat", args->lat_deg, "Latitude of the start [deg]")
      ->check(CLI::Range(-80.0, 80.0))
      ->capture_default_str();
  cmd->add_option("--report-every", args->report_s, "Stationary-run report interval [s]")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  cmd->callback([args, grades] {
    sim::FreeInertialOptions o;
    o.imu = grades.at(args->imu)();
    o.seed = args->seed;
    o.imu_dt = Time::fromSeconds(1.0 / args->rate_hz);
    const geo::Lla start{args->lat_deg * constants::kDegToRad, 0.0, 300.0};
    std::printf("magvis ins-demo: IMU grade '%s', seed %llu\n", args->imu.c_str(),
                static_cast<unsigned long long>(args->seed));
    runOne("Stationary", sim::stationaryProfile(start, 3600.0), o, args->report_s);
    runOne("2 g coordinated turns and a climb", sim::turnAndClimbProfile(start), o, 60.0);
  });
}

}  // namespace magvis::app
