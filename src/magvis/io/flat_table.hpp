#pragma once
// The columns of a flat flight (the MagNav.jl / SGL layout: one column per
// signal, all of one length), whatever file holds them, told apart by their
// content, not their name:
//   HDF5 (also MATLAB v7.3 .mat files, which are HDF5): root 1-D datasets;
//   CSV: a header row of column names (after a UTF-8 byte order mark, if
//     the file starts with one), then one row per sample, comma
//     separated; an empty field or NaN (any case) is NaN, anything else that
//     is not a whole number is an error naming the file, the line and the
//     column (numbers written with 17 significant digits read back exactly);
//   MATLAB v5 .mat (matio): root double vectors by name, or MagNav.jl's
//     MATLAB-companion structs `traj` (the truth and the sensors, by name) and
//     `ins_data` (the INS: field `lat` is column `ins_lat`, and so on).
// The same flight in any of them reads to the same numbers, bit for bit.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/io/h5.hpp"

namespace magvis::io {

enum class FlatFormat { kHdf5, kCsv, kMat5 };
const char* toString(FlatFormat f);
/// What a format calls one of its columns: "dataset", "column", "variable".
const char* columnWord(FlatFormat f);

class FlatTable {
 public:
  /// Opens the file and tells its format. Errors: the file cannot be read, a
  /// CSV whose header or rows are malformed, a MAT file matio cannot read.
  static Result<FlatTable> open(const std::string& path);

  FlatFormat format() const { return format_; }
  const std::string& path() const { return path_; }
  bool has(const std::string& name) const;
  /// Every column name (sorted).
  std::vector<std::string> names() const;
  /// A column as a vector; errors name the file and the column (absent, not
  /// one-dimensional, not numeric).
  Result<VecX> column(const std::string& name) const;

 private:
  FlatTable(std::string path, FlatFormat f) : path_(std::move(path)), format_(f) {}
  std::string path_;
  FlatFormat format_;
  std::optional<H5File> h5_;          // kHdf5
  std::map<std::string, VecX> cols_;  // kCsv, kMat5: read at open (flat flights are small)
};

/// Writes `names` and `columns` (each of one length) as `format`; the file is
/// replaced. CSV numbers are written with 17 significant digits (NaN as NaN),
/// MAT v5 as root double column vectors.
Result<void> writeFlatTable(const std::string& path, FlatFormat format,
                            const std::vector<std::pair<std::string, VecX>>& columns);

}  // namespace magvis::io
