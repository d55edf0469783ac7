#include "magvis/mag/main_field.hpp"

#include <GeographicLib/MagneticModel.hpp>

#include <cmath>
#include <filesystem>
#include <system_error>

#include "magvis/core/constants.hpp"

namespace magvis::mag {

namespace c = magvis::constants;

std::vector<std::string> MainField::bundledFolders() {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  // Beside the installed binary: <prefix>/bin/magvis -> <prefix>/share/magvis/magnetic.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back((exe.parent_path().parent_path() / "share" / "magvis" / "magnetic").string());
  // The source tree it was built from.
  out.emplace_back(MAGVIS_SOURCE_DATA_DIR "/magnetic");
  return out;
}

Result<MainField> MainField::load(const std::string& name, const std::string& dir) {
  std::string folder = dir;
  if (folder.empty()) {
    for (const std::string& d : bundledFolders()) {
      std::error_code ec;
      if (std::filesystem::exists(std::filesystem::path(d) / (name + ".wmm"), ec)) {
        folder = std::filesystem::path(d).lexically_normal().string();
        break;
      }
    }
  }
  try {
    auto m = std::make_shared<const GeographicLib::MagneticModel>(name, folder);
    std::string loaded_from = m->MagneticModelDirectory();  // before m is moved into the argument
    return MainField(name, std::move(loaded_from), std::move(m));
  } catch (const std::exception& e) {
    const std::string where = dir.empty() ? "GeographicLib's default magnetic folder (" +
                                                GeographicLib::MagneticModel::DefaultMagneticPath() + ")"
                                          : "folder '" + dir + "'";
    return Error{"magnetic model '" + name + "' cannot be loaded from " + where + ": " + e.what() +
                 ". Get it with `geographiclib-get-magnetic " + name +
                 "` or point the model folder (or GEOGRAPHICLIB_MAGNETIC_PATH) at it"};
  }
}

MainField MainField::dipoleFallback() { return MainField("dipole (WMM2025 degree 1)", "", nullptr); }

std::string MainField::description() const { return folder_.empty() ? name_ : name_ + " from " + folder_; }

MainField MainField::loadOrDipole(const std::string& name, const std::string& dir, std::string* warning) {
  auto m = load(name, dir);
  if (m) return std::move(*m);
  if (warning) {
    *warning = m.error().message + ". Using the built-in dipole field instead: for simulation only, not for "
                                   "navigation on real data";
  }
  return dipoleFallback();
}

namespace {

// WMM2025 degree-1 Gauss coefficients [nT] and secular variation [nT/yr]
// (WMM2025.COF, epoch 2025.0), reference radius 6371.2 km.
constexpr double kG10 = -29351.8, kG11 = -1410.8, kH11 = 4545.4;
constexpr double kG10dot = 12.0, kG11dot = 9.7, kH11dot = -21.5;
constexpr double kWmmRadius = 6371200.0;

// Dipole field in geodetic NED (WMM2025 report eqs. 10-17, truncated at n = 1).
Vec3 dipoleNed(double year, const geo::Lla& p) {
  const double t = year - 2025.0;
  const double g10 = kG10 + kG10dot * t, g11 = kG11 + kG11dot * t, h11 = kH11 + kH11dot * t;
  const Vec3 r_e = geo::llaToEcef(p);
  const double r = r_e.norm();
  const double lat_c = std::asin(r_e.z() / r);  // geocentric latitude
  const double lon = p.lon_rad;
  const double st = std::cos(lat_c), ct = std::sin(lat_c);  // θ = colatitude
  const double q = std::pow(kWmmRadius / r, 3);
  const double a = g11 * std::cos(lon) + h11 * std::sin(lon);
  const double Br = 2.0 * q * (g10 * ct + a * st);
  const double Bt = -q * (-g10 * st + a * ct);
  const double Bp = -q * (-g11 * std::sin(lon) + h11 * std::cos(lon));
  const double Xc = -Bt, Yc = Bp, Zc = -Br;  // geocentric north, east, down
  const double d = lat_c - p.lat_rad;
  return {Xc * std::cos(d) - Zc * std::sin(d), Yc, Xc * std::sin(d) + Zc * std::cos(d)};
}

}  // namespace

MainFieldValue MainField::at(double year, const geo::Lla& p) const {
  MainFieldValue v;
  if (model_) {
    double be = 0.0, bn = 0.0, bu = 0.0;  // GeographicLib: east, north, up
    (*model_)(year, p.lat_rad * c::kRadToDeg, p.lon_rad * c::kRadToDeg, p.h_m, be, bn, bu);
    v.B_n_nT = Vec3(bn, be, -bu);
  } else {
    v.B_n_nT = dipoleNed(year, p);
  }
  const double bn = v.B_n_nT.x(), be = v.B_n_nT.y(), bu = -v.B_n_nT.z();
  v.horizontal_nT = std::hypot(bn, be);
  v.total_nT = v.B_n_nT.norm();
  v.declination_rad = std::atan2(be, bn);
  v.inclination_rad = std::atan2(-bu, v.horizontal_nT);
  return v;
}

double MainField::validFromYear() const { return model_ ? model_->MinTime() : 2025.0; }
double MainField::validUntilYear() const { return model_ ? model_->MaxTime() : 2030.0; }

Result<MainField> loadMainField(const MainFieldOptions& o, std::string* warning) {
  if (o.allow_dipole) return MainField::loadOrDipole(o.name, o.dir, warning);
  return MainField::load(o.name, o.dir);
}

Vec3 toBody(const Vec3& B_n_nT, const Mat3& C_n_b) { return C_n_b.transpose() * B_n_nT; }

}  // namespace magvis::mag
