#pragma once
// Earth's main (core) field from a spherical-harmonic model (the World
// Magnetic Model) through GeographicLib::MagneticModel. Field in nT,
// resolved in NED; angles in radians. Seed chapter §2.1 (core field).
#include <memory>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/geo/wgs84.hpp"

namespace GeographicLib {
class MagneticModel;
}

namespace magvis::mag {

/// Which main-field model to load and from where.
struct MainFieldOptions {
  std::string name = "wmm2025";  ///< model name (GeographicLib magnetic model)
  std::string dir;               ///< folder; empty: GEOGRAPHICLIB_MAGNETIC_PATH, then GeographicLib's default
  bool allow_dipole = false;     ///< fall back to the built-in dipole (simulation only)
};

struct MainFieldValue {
  Vec3 B_n_nT = Vec3::Zero();    ///< field north, east, down [nT]
  double total_nT = 0.0;         ///< F = |B| [nT]
  double horizontal_nT = 0.0;    ///< H [nT]
  double declination_rad = 0.0;  ///< D, east of north [rad]
  double inclination_rad = 0.0;  ///< I, down from horizontal [rad]
};

class MainField {
 public:
  /// Loads model `name` (e.g. "wmm2025") from folder `dir`. An empty `dir`
  /// searches the bundled folders (bundledFolders(): the model shipped with
  /// magvis), then GeographicLib's own places: $GEOGRAPHICLIB_MAGNETIC_PATH,
  /// then its compiled-in default. The error names the model, the folder and
  /// the cause.
  static Result<MainField> load(const std::string& name, const std::string& dir = "");
  /// Where magvis ships its magnetic models (data/magnetic in the source tree,
  /// share/magvis/magnetic when installed), in the order searched: beside the
  /// running binary (../share/magvis/magnetic), then the source tree it was
  /// built from.
  static std::vector<std::string> bundledFolders();

  /// The degree-1 (dipole) part of WMM2025 with its secular variation, built
  /// in: a fallback for simulation when no model files are installed. Its
  /// total intensity is off from the full model by ~23 % RMS over the globe and
  /// by up to ~85 % in the South Atlantic Anomaly. Never use it to navigate on
  /// real data: check isDipoleFallback().
  static MainField dipoleFallback();

  /// load(), or the dipole fallback when the model cannot be loaded; then
  /// `warning` (if given) receives the reason and that it is for simulation only.
  static MainField loadOrDipole(const std::string& name, const std::string& dir, std::string* warning);

  /// The field at decimal year `year` and geodetic position `p`.
  MainFieldValue at(double year, const geo::Lla& p) const;
  bool isDipoleFallback() const { return model_ == nullptr; }

  const std::string& name() const { return name_; }
  /// The folder the model was loaded from (empty: the built-in dipole).
  const std::string& folder() const { return folder_; }
  /// "wmm2025 from /usr/share/magvis/magnetic", or the dipole's name.
  std::string description() const;
  double validFromYear() const;
  double validUntilYear() const;

 private:
  MainField(std::string name, std::string folder, std::shared_ptr<const GeographicLib::MagneticModel> m)
      : name_(std::move(name)), folder_(std::move(folder)), model_(std::move(m)) {}
  std::string name_;
  std::string folder_;
  std::shared_ptr<const GeographicLib::MagneticModel> model_;  // null: dipole fallback
};

/// Loads the model `o` asks for. When it cannot be loaded: an error, unless
/// o.allow_dipole, in which case the dipole fallback with `warning` set.
Result<MainField> loadMainField(const MainFieldOptions& o, std::string* warning);

/// The main field resolved in body axes for attitude C_n_b: B_b = C_n_bᵀ B_n.
Vec3 toBody(const Vec3& B_n_nT, const Mat3& C_n_b);

}  // namespace magvis::mag
