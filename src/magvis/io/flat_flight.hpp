#pragma once
// Flight files in the MagNav.jl / SGL flat layout: one column per signal, all
// of the same length, sampled together at a uniform rate (10 Hz for the public
// SGL flights): `tt` [s], `lat`, `lon`, `alt`, `ins_*`, `flux_a_x/y/z`,
// `mag_1_uc`, `mag_1_c`, … (docs/file-formats.md), in HDF5 (root 1-D
// datasets), CSV or MATLAB .mat (io/flat_table.hpp: the same flight in any of
// them reads to the same numbers).
#include <string>
#include <utility>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/io/flat_table.hpp"

namespace magvis::io {

struct FlatColumns {
  std::string path;
  VecX tt;                                            ///< time [s]
  std::vector<std::pair<std::string, VecX>> columns;  ///< in the order asked for
  /// The column called `name` (must have been read).
  const VecX& operator[](const std::string& name) const;
};

/// Reads `tt` and the named root datasets; each must be 1-D with the length of
/// `tt`. Errors name the file, the dataset and what is wrong.
Result<FlatColumns> readFlatColumns(const std::string& path, const std::vector<std::string>& names);

/// Writes `tt` and the columns (truncating the file) in the format of the
/// path's extension (flatFormatFor): .csv, .mat (v5), else HDF5 root 1-D datasets;
/// through `<path>.partial` and a rename (core/partial_file.hpp); with
/// `complete` false the file is left as `<path>.partial` (an interrupted
/// writer's data).
Result<void> writeFlatColumns(const std::string& path, const FlatColumns& f, bool complete = true);
/// The format a path's extension asks for: .csv CSV, .mat MATLAB v5, else HDF5.
FlatFormat flatFormatFor(const std::string& path);

/// Time base of a record: finite, strictly increasing; the nominal period is
/// the median step.
struct TimeBase {
  double period_s = 0.0;
  double rate_Hz = 0.0;
  std::size_t gaps = 0;      ///< steps longer than 1.5 periods
  double first_gap_s = 0.0;  ///< time of the first such step (when gaps > 0)
};
/// Errors name `where`, the sample index and the value.
Result<TimeBase> timeBase(const VecX& tt, const std::string& where);

/// Index range [first, last) of the samples with t0 ≤ tt ≤ t1. Errors when the
/// range is empty or reaches outside the record.
Result<std::pair<Eigen::Index, Eigen::Index>> timeSegment(const VecX& tt, double t0_s, double t1_s,
                                                          const std::string& where);

}  // namespace magvis::io
