#pragma once
// The magvis-flight file (HDF5, format "magvis-flight", version 1): its
// layout, and the parts of it read or written apart from the streams (the
// map, the magnetometer columns, the fixes' has_height). Written by the
// session's FlightFileWriter (session/flight_writers.hpp) as a simulation
// runs; read by the flight reader (io/flight_reader.hpp). Layouts:
// docs/file-formats.md.
//
// magvis-flight: one 2-D dataset per stream, rows in time order, each with its
// own time column t_s [s since the start] and a "columns" attribute naming the
// columns; SI units (rad, m, m/s, nT):
//   /imu            t_s dt_s dtheta_x dtheta_y dtheta_z dv_x dv_y dv_z
//   /scalar_mag     t_s value_nT main_nT anomaly_nT temporal_nT diurnal_nT aircraft_nT noise_nT
//   /vector_mag     t_s x_nT y_nT z_nT earth_x_nT earth_y_nT earth_z_nT aircraft_x_nT aircraft_y_nT aircraft_z_nT
//   /baro           t_s alt_m true_alt_m bias_m
//   /position_fix   t_s available_s lat_rad lon_rad h_m var_n_m2 var_e_m2 var_d_m2
//   /position_fix_has_height  has_height (1: 3-D fix, 0: N, E only), one row per /position_fix row
//   /position_fix_outage  t_s reason (0 water, 1 forest, 2 cloud)
//   /base_station   t_s value_nT variation_nT (a magnetic base station's total field, and for evaluation
//                   the temporal variation it recorded; only with the scenario's base_station.enabled)
//   /truth          t_s lat_rad lon_rad h_m vn ve vd qw qx qy qz roll pitch yaw leg
//                   f_x f_y f_z w_x w_y w_z (specific force, angular rate: interval means)
//                   ins_lat_rad ins_lon_rad ins_h_m ins_vn ins_ve ins_vd ins_roll ins_pitch ins_yaw
//                   (truth — for evaluation only — and the free-running INS on the measured IMU)
//   /map/map (ny×nx nT), /map/yy (lat deg), /map/xx (lon deg), /map/alt (m): the anomaly map used
//   /terrain/classes, /terrain/clouds (ny×nx), attributes north0_m, east0_m, cell_m
//   /tolles_lawson_true  the aircraft field's equivalent Tolles-Lawson coefficients (18)
//   /scenario       the effective scenario (YAML text, every default filled in)
// Root attributes: format, version. No wall-clock time is stored: the file is a
// function of the scenario only, and the same scenario gives the same bytes.
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::io {

constexpr const char* kFlightFormat = "magvis-flight";  ///< the root attribute "format"
constexpr double kFlightVersion = 1.0;                  ///< the root attribute "version"
constexpr const char* kFixHasHeight = "/position_fix_has_height";

constexpr const char* kBaseStation = "/base_station";

/// A base station's record: times [s] and readings [nT], in time order.
struct BaseStationRecord {
  std::vector<double> t_s, value_nT;
  double datum_nT = 0.0;  ///< the median reading: subtracted with the readings
  double period_s = 0.0;  ///< the median spacing of the readings
};

/// The /base_station record of a magvis-flight file (nullopt: the file has
/// none). Every time and reading finite and the times increasing, or an error
/// naming the file, the row and the column.
Result<std::optional<BaseStationRecord>> readBaseStation(const std::string& path);

/// The temporal variation the record gives at t: the reading interpolated
/// linearly in time, less the datum; within one period (period_s) beyond
/// either end, the end reading. nullopt farther outside the record, or across
/// a gap of more than `max_gap_s` between two readings.
std::optional<double> baseStationVariation(const BaseStationRecord& r, double t_s, double max_gap_s);

/// Writes /map (map, xx, yy, alt, mask) and its "source" attribute.
Result<void> writeFlightMap(H5File& f, const mag::Map& map, const std::string& source);

/// The magnetometer columns of a flight file as flat columns named
/// <flux>_x/_y/_z and <scalar> with `tt`: from the MagNav.jl/SGL flat layout
/// directly, or from a magvis-flight file (its /vector_mag and /scalar_mag
/// streams, which share their times; there <flux> and <scalar> are only names).
Result<FlatColumns> readMagnetometerColumns(const std::string& path, const std::string& flux,
                                            const std::string& scalar);

/// One /position_fix_has_height value (row `row` of the dataset at `where`):
/// 1 true, 0 false, anything else an error naming it.
Result<bool> hasHeightValue(const std::string& where, std::size_t row, double v);

}  // namespace magvis::io
