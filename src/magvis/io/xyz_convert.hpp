#pragma once
// Survey XYZ (Geosoft Oasis montaj ASCII), the format SGL delivers its
// flights in, converted to the MagNav.jl flat layout in HDF5 (`magvis
// convert`), streaming: constant memory whatever the file's size, the output
// written a chunk of rows at a time.
//
// The input: comment lines start with `/`; the last comment line before the
// first data line names the columns (whitespace separated); data lines hold
// one whitespace-separated value per column; `*` is a dummy (NaN). A `LINE`
// column holds the line numbers (`1003.01`); Geosoft's `Line 1003.01` (or
// `Tie …`) header lines set it instead when there is no such column, written
// as the column `line`. Column names are mapped to MagNav.jl's field names
// (xyzFieldName; the table in docs/file-formats.md), unknown ones kept under
// their own lower-case names.
//
// Bad lines (a value that is not a number, another count of values than the
// header's, a line that is neither a comment, a line header nor data) stop the
// conversion with the line number and nothing is repaired. The output is
// written under a temporary name (OUT.partial, core/partial_file.hpp) and
// renamed at the end, so an interrupted or failed conversion never leaves a
// file that looks complete: a failure removes it; a stop (XyzOptions::stop)
// closes it as a valid file with the rows converted so far and the root
// attributes complete = 0 and interrupted (the last input line read), and
// leaves it under OUT.partial.
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "magvis/core/result.hpp"

namespace magvis::io {

struct XyzOptions {
  std::vector<std::string> lines;  ///< only these lines (as written, e.g. "1003.02"); empty: all
  std::size_t chunk_rows = 65536;  ///< rows per HDF5 chunk (and per write)
  /// Asked every 4096 input lines and at the end: true stops the conversion
  /// (empty: never).
  std::function<bool()> stop;
};

struct XyzSummary {
  std::uint64_t rows = 0;                                    ///< rows written
  std::uint64_t rows_skipped = 0;                            ///< data rows of lines not selected
  std::uint64_t dummies = 0;                                 ///< `*` values (written as NaN)
  std::uint64_t bytes = 0;                                   ///< input size read
  std::vector<std::pair<std::string, std::string>> columns;  ///< (XYZ name, output name), in order
  std::vector<std::string> lines;                            ///< the lines written, in order of appearance
  bool complete = true;  ///< false: stopped, the rows so far in `written` (OUT.partial)
  std::string written;   ///< the file written: OUT, or OUT.partial when stopped
};

/// MagNav.jl's field name for an SGL XYZ column (`TIME` → `tt`,
/// `COMPMAG1` → `mag_1_c`, `FLUXB_X` → `flux_b_x`, …), case-insensitive;
/// an unknown name lower-cased.
std::string xyzFieldName(const std::string& xyz_name);

/// Converts `in` to `out` (HDF5, root 1-D datasets). Errors name the file, the
/// line and the column.
Result<XyzSummary> convertXyz(const std::string& in, const std::string& out, const XyzOptions& o = {});

}  // namespace magvis::io
