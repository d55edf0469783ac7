#pragma once
// A read-only HDF5 file driver (virtual file layer) for the files magvis reads:
// every read is checked against the file's real size before it touches
// memory, and HDF5's metadata accumulator is not used. HDF5 1.10.8, with its
// default (sec2) driver, crashes on some corrupt files before any of its own
// checks: a B-tree child stored as the undefined address makes the
// accumulator grow to an impossible size and copy into the NULL it got
// (found by fuzz_flight_flat, in H5Gget_info). With this driver the same read
// fails with "read of N bytes at byte A is outside the file of M bytes", and
// the open, listing or read reports it as an error. Reads past the end of the
// file but inside its end-of-address are zero-filled, as sec2 does.
// Internal to io/h5.cpp; HDF5 types stay in this module.
#include <hdf5.h>

namespace magvis::io::detail {

/// The driver's identifier, registered with HDF5 on the first call (a negative
/// value if registration failed: the caller falls back to HDF5's default).
hid_t checkedReadDriver();

}  // namespace magvis::io::detail
