// `magvis field`: the main (core) field at a point and date.
#include <cstdio>
#include <memory>
#include <string>

#include "magvis/config/main_field_config.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/mag/main_field.hpp"
#include "cli_util.hpp"
#include "subcommands.hpp"

namespace magvis::app {

void addField(CLI::App& app) {
  struct Args {
    double lat = 0.0, lon = 0.0, alt = 0.0, year = 2026.0;
    std::string config;
    mag::MainFieldOptions model;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "field", "Main magnetic field (World Magnetic Model via GeographicLib) at a point: NED components,\n"
               "F, H, declination, inclination. WMM2025 ships with magvis (data/magnetic; share/magvis/magnetic\n"
               "when installed) and is found by itself; other models or files: a folder given by --model-dir,\n"
               "the config key magnetic_model.dir, GEOGRAPHICLIB_MAGNETIC_PATH, or GeographicLib's default folder\n"
               "(`geographiclib-get-magnetic NAME`).");
  cmd->add_option("--lat", a->lat, "Geodetic latitude [deg]")->required()->check(CLI::Range(-90.0, 90.0));
  cmd->add_option("--lon", a->lon, "Longitude [deg]")->required()->check(CLI::Range(-180.0, 360.0));
  cmd->add_option("--alt", a->alt, "Height above the WGS-84 ellipsoid [m]")->capture_default_str();
  cmd->add_option("--date", a->year, "Decimal year")->capture_default_str();
  cmd->add_option("--config", a->config, "YAML file with a magnetic_model section (flags override it)");
  auto* name = cmd->add_option("--model", a->model.name, "Model name")->capture_default_str();
  auto* dir = cmd->add_option("--model-dir", a->model.dir, "Folder holding <model>.wmm and <model>.wmm.cof");
  auto* dip = cmd->add_flag("--allow-dipole", a->model.allow_dipole,
                            "Use the built-in dipole when the model cannot be loaded (simulation only)");
  cmd->callback([a, name, dir, dip] {
    mag::MainFieldOptions o = a->model;
    if (!a->config.empty()) {
      auto c = config::readMainFieldOptions(a->config);
      if (!c) fail("field", c.error().message);
      o = *c;
      if (name->count()) o.name = a->model.name;
      if (dir->count()) o.dir = a->model.dir;
      if (dip->count()) o.allow_dipole = true;
    }
    std::string warning;
    auto f = mag::loadMainField(o, &warning);
    if (!f) fail("field", f.error().message);
    if (!warning.empty()) std::fprintf(stderr, "magvis field: warning: %s\n", warning.c_str());
    if (a->year < f->validFromYear() || a->year > f->validUntilYear()) {
      std::fprintf(stderr, "magvis field: warning: %.3f is outside %s's validity %.1f..%.1f\n", a->year,
                   f->name().c_str(), f->validFromYear(), f->validUntilYear());
    }
    const auto v = f->at(a->year, {a->lat * constants::kDegToRad, a->lon * constants::kDegToRad, a->alt});
    std::printf("model        %s\n", f->description().c_str());
    std::printf("north east down  %.1f %.1f %.1f nT\n", v.B_n_nT.x(), v.B_n_nT.y(), v.B_n_nT.z());
    std::printf("F %.1f nT, H %.1f nT, D %.2f deg, I %.2f deg\n", v.total_nT, v.horizontal_nT,
                v.declination_rad * constants::kRadToDeg, v.inclination_rad * constants::kRadToDeg);
  });
}

}  // namespace magvis::app
