#pragma once
// A bounded check of a netCDF-3 header (the classic formats: CDF-1 classic,
// CDF-2 64-bit offset, CDF-5 64-bit data) before GDAL's netCDF driver hands
// the file to libnetcdf. libnetcdf (4.9) allocates, and zeroes, by the counts
// the header declares before it reads what they count: a corrupt count of
// 2^32 - 1 dimensions costs it tens of gigabytes and more than 30 s under the
// sanitizers (found by fuzz_map_gdal).
#include <string>

#include "magvis/core/result.hpp"

namespace magvis::io {

/// The file starts with 'C', 'D', 'F' and the version byte 1, 2 or 5 (a
/// netCDF classic, 64-bit offset or 64-bit data file).
bool hasNetcdf3Signature(const std::string& path);

/// Parses the header of a netCDF-3 file (numrecs, the dimensions, the global
/// attributes, the variables with their attributes) as the netCDF classic
/// format specification lays it out, reading at most its first 64 MiB, and
/// refuses it when a declared count cannot fit in the bytes left, a name is
/// longer than NC_MAX_NAME (256), a tag or nc_type is unknown, a dimid names
/// no dimension, or the header runs past the end of the file. Nothing is
/// allocated by a declared count. The error names the file, the field and
/// its value. A file without the netCDF-3 signature passes.
Result<void> checkNetcdf3Header(const std::string& path);

}  // namespace magvis::io
