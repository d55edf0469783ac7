#pragma once
// The readers of a flat flight (io/flat_table.hpp: HDF5, CSV or MATLAB v5,
// told apart by content) on one file, as `magvis run` (an INS flight),
// `magvis calibrate` and `compensate` (the magnetometer columns) read it.
#include <string>

#include "fuzz_support.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flat_ins.hpp"
#include "magvis/io/flat_table.hpp"
#include "magvis/io/flight_file.hpp"

namespace magvis::fuzz {

inline void readFlatFlight(const std::string& p) {
  auto t = io::FlatTable::open(p);
  checkError(t);
  if (t)
    for (const std::string& name : t->names()) checkError(t->column(name));
  (void)io::whyNotAFlatInsFlight(p);
  checkError(io::readFlatInsFlight(p));
  io::FlatInsOptions o;
  o.core = "igrf";
  o.diurnal = "diurnal";
  checkError(io::readFlatInsFlight(p, o));
  checkError(io::readMagnetometerColumns(p, "flux_a", "mag_1_uc"));
  auto c = io::readFlatColumns(p, {"mag_1_uc", "flux_a_x", "flux_a_y", "flux_a_z"});
  checkError(c);
  if (c) {
    checkError(io::timeBase(c->tt, p));
    checkError(io::timeSegment(c->tt, 0.0, 1.0, p));
  }
}

}  // namespace magvis::fuzz
