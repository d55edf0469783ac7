#pragma once
// Flights in the MagNav.jl / SGL flat layout that carry an INS output
// (`ins_*` datasets) rather than raw IMU samples, read for open-loop
// navigation (docs/file-formats.md, "Open-loop flights").
//
// Two conventions exist and are told apart by the velocity datasets:
//   MagNav.jl minimal files (and `magvis simulate --magnav`): `ins_lat`,
//     `ins_lon` in degrees, `ins_vn`, `ins_ve`, `ins_vd` (NED) [m/s];
//   SGL flights (10 Hz): `ins_lat`, `ins_lon` in radians, `ins_vn`, `ins_vw`,
//     `ins_vu` (north, west, up) [m/s].
// Both have `ins_alt` [m] and `ins_roll`, `ins_pitch`, `ins_yaw` [deg]. The
// velocity is optional in the MagNav.jl layout (its minimal files, `get_XYZ0`,
// have none): without `ins_vn`, `ins_ve`, `ins_vd` it is derived from the INS
// positions and times by central differences (velocityFromPosition), and the
// run's notes say so; `ins_tt`, when present, must equal `tt`. The
// units are checked, not guessed: a latitude outside its unit's range, or one
// that agrees with the truth `lat` only in the other unit, is an error naming
// the dataset. Specific force: `ins_fn`, `ins_fe`, `ins_fd` [m/s²] when present,
// else from the INS velocity by central differences through the navigation
// equation, f = dv/dt + (2ω_ie + ω_en) × v − g (MagNav.jl differences the
// velocity likewise, with gravity alone).
//
// Times: every `tt` must be a time (finite, within ±1e9 s; else an error
// naming the row and the value). A row out of order or a duplicated time is
// passed on as it is, for the engine to count (time reversal, duplicate); a
// record that runs backwards (its last time before its first) or whose
// median step is below 0.1 ms (an INS rate above 10 kHz) is refused.
//
// The truth, when present (`lat`, `lon` [deg], `alt` [m]; optionally `vn`,
// `ve`, `vd` [m/s] and `roll`, `pitch`, `yaw` [deg]), is returned for
// evaluation only; with the attitude but without `vn`, `ve`, `vd` (MagNav.jl's
// minimal layout) its velocity is derived from its positions, so that the
// evaluation has the full state (NEES, CRLB).
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis::io {

enum class FlatInsConvention { kMagnavMinimal, kSgl };
const char* describe(FlatInsConvention c);

struct FlatInsOptions {
  std::string mag = "mag_1_c";  ///< compensated scalar magnetometer dataset [nT]
  std::string core;             ///< dataset of the core field to subtract (e.g. `igrf`); empty: none in the file
  std::string diurnal;          ///< dataset of a measured temporal variation to subtract; empty: none
  std::string baro = "baro";    ///< barometric altitude dataset [m], used when present
};

struct FlatInsFlight {
  std::string path;
  FlatInsConvention convention = FlatInsConvention::kMagnavMinimal;
  bool specific_force_in_file = false;
  bool velocity_in_file = true;  ///< false: derived from the positions (velocityFromPosition)
  double period_s = 0.0;
  std::vector<InsSolutionSample> ins;  ///< one per row
  VecX mag_nT;                         ///< the scalar column, minus core and diurnal when given
  std::optional<VecX> baro_m;          ///< when the file has it
  std::vector<TruthSample> truth;      ///< one per row, or empty
  bool truth_has_velocity = false, truth_has_attitude = false;
  bool truth_velocity_derived = false;  ///< no vn/ve/vd: derived from the truth positions (velocityFromPosition)
  std::vector<std::string> notes;       ///< what was read and how (printed by `magvis run`)
};

/// Specific force resolved in NED [m/s²] from a velocity series: central
/// differences of v through the navigation equation f = dv/dt + (2ω_ie + ω_en)
/// × v − g (one-sided at the ends). Rows with a non-finite time, position or
/// velocity are skipped by their neighbours and get NaN; a finite row out of
/// time order is skipped too and takes the value of the good row before it.
std::vector<Vec3> specificForceFromVelocity(const std::vector<double>& t_s, const std::vector<double>& lat_rad,
                                            const std::vector<double>& h_m, const std::vector<Vec3>& v_n);

/// Velocity in NED [m/s] from a position series: central differences of
/// latitude, longitude and height in time, scaled by the radii of curvature
/// at each row (R_N + h, (R_E + h) cos L; one-sided at the ends), with the
/// same handling of bad rows as specificForceFromVelocity. MagNav.jl derives a
/// missing INS velocity likewise, differencing UTM coordinates instead.
std::vector<Vec3> velocityFromPosition(const std::vector<double>& t_s, const std::vector<double>& lat_rad,
                                       const std::vector<double>& lon_rad, const std::vector<double>& h_m);

/// True when `path` is a flat table (io/flat_table.hpp) with `tt` and
/// `ins_lat` (a flat INS flight).
bool isFlatInsFlight(const std::string& path);
/// Empty when isFlatInsFlight(path); else what it lacks ("no column 'tt'
/// (time [s])", "no dataset 'ins_lat' …") or why it cannot be read.
std::string whyNotAFlatInsFlight(const std::string& path);

Result<FlatInsFlight> readFlatInsFlight(const std::string& path, const FlatInsOptions& o = {});

}  // namespace magvis::io
