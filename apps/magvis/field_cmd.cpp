// `magvis field`: the main (core) field at a point and date.
#include <cstdio>
#include <memory>
#include <string>

#include "magvis/core/constants.hpp"
#include "magvis/mag/main_field.hpp"
#include "subcommands.hpp"

namespace magvis::app {

void addField(CLI::App& app) {
  struct Args {
    double lat = 0.0, lon = 0.0, alt = 0.0, year = 2026.0;
    std::string model = "wmm2025", dir;
    bool allow_dipole = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "field",
      "Main magnetic field (World Magnetic Model via GeographicLib) at a point: NED components,\n"
      "F, H, declination, inclination. Model files: `geographiclib-get-magnetic wmm2025`, or a\n"
      "folder given by --model-dir or GEOGRAPHICLIB_MAGNETIC_PATH.");
  cmd->add_option("--lat", a->lat, "Geodetic latitude [deg]")->required()->check(CLI::Range(-90.0, 90.0));
  cmd->add_option("--lon", a->lon, "Longitude [deg]")->required()->check(CLI::Range(-180.0, 360.0));
  cmd->add_option("--alt", a->alt, "Height above the WGS-84 ellipsoid [m]")->capture_default_str();
  cmd->add_option("--date", a->year, "Decimal year")->capture_default_str();
  cmd->add_option("--model", a->model, "Model name")->capture_default_str();
  cmd->add_option("--model-dir", a->dir, "Folder holding <model>.wmm and <model>.wmm.cof");
  cmd->add_flag("--allow-dipole", a->allow_dipole,
                "Use the built-in dipole when the model cannot be loaded (simulation only)");
  cmd->callback([a] {
    std::string warning;
    mag::MainField f = a->allow_dipole ? mag::MainField::loadOrDipole(a->model, a->dir, &warning)
                                  : [&] {
                                      auto m = mag::MainField::load(a->model, a->dir);
                                      if (!m) {
                                        std::fprintf(stderr, "magvis field: %s\n", m.error().message.c_str());
                                        throw CLI::RuntimeError(2);
                                      }
                                      return std::move(*m);
                                    }();
    if (!warning.empty()) std::fprintf(stderr, "magvis field: warning: %s\n", warning.c_str());
    if (a->year < f.validFromYear() || a->year > f.validUntilYear()) {
      std::fprintf(stderr, "magvis field: warning: %.3f is outside %s's validity %.1f..%.1f\n", a->year,
                   f.name().c_str(), f.validFromYear(), f.validUntilYear());
    }
    const auto v = f.at(a->year, {a->lat * constants::kDegToRad, a->lon * constants::kDegToRad, a->alt});
    std::printf("model        %s\n", f.name().c_str());
    std::printf("north east down  %.1f %.1f %.1f nT\n", v.B_n_nT.x(), v.B_n_nT.y(), v.B_n_nT.z());
    std::printf("F %.1f nT, H %.1f nT, D %.2f deg, I %.2f deg\n", v.total_nT, v.horizontal_nT,
                v.declination_rad * constants::kRadToDeg, v.inclination_rad * constants::kRadToDeg);
  });
}

}  // namespace magvis::app
