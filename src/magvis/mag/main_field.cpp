#include "magvis/mag/main_field.hpp"

#include <GeographicLib/MagneticModel.hpp>

#include <cmath>

#include "magvis/core/constants.hpp"

namespace magvis::mag {

namespace c = magvis::constants;

Result<MainField> MainField::load(const std::string& name, const std::string& dir) {
  try {
    auto m = std::make_shared<const GeographicLib::MagneticModel>(name, dir);
    return MainField(name, std::move(m));
  } catch (const std::exception& e) {
    const std::string where =
        dir.empty() ? "GeographicLib's default magnetic folder (" +
                          GeographicLib::MagneticModel::DefaultMagneticPath() + ")"
                    : "folder '" + dir + "'";
    return Error{"magnetic model '" + name + "' cannot be loaded from " + where + ": " + e.what() +
                 ". Get it with `geographiclib-get-magnetic " + name +
                 "` or point the model folder (or GEOGRAPHICLIB_MAGNETIC_PATH) at it"};
  }
}

MainFieldValue MainField::at(double year, const geo::Lla& p) const {
  double be = 0.0, bn = 0.0, bu = 0.0;  // GeographicLib: east, north, up
  (*model_)(year, p.lat_rad * c::kRadToDeg, p.lon_rad * c::kRadToDeg, p.h_m, be, bn, bu);
  MainFieldValue v;
  v.B_n_nT = Vec3(bn, be, -bu);
  v.horizontal_nT = std::hypot(bn, be);
  v.total_nT = v.B_n_nT.norm();
  v.declination_rad = std::atan2(be, bn);
  v.inclination_rad = std::atan2(-bu, v.horizontal_nT);
  return v;
}

double MainField::validFromYear() const { return model_->MinTime(); }
double MainField::validUntilYear() const { return model_->MaxTime(); }

Vec3 toBody(const Vec3& B_n_nT, const Mat3& C_n_b) { return C_n_b.transpose() * B_n_nT; }

}  // namespace magvis::mag
