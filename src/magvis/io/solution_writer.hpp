#pragma once
// Navigation solution files: HDF5 at every solution (chunked, never held in
// memory whole) and CSV decimated for a quick look.
//   /solution  t_s lat_rad lon_rad h_m vn ve vd roll pitch yaw
//              sigma_n_m sigma_e_m sigma_d_m sigma_vn sigma_ve sigma_vd
//              sigma_roll sigma_pitch sigma_yaw mag_bias_nT health
//              mag_innovation_nT mag_sqrt_s_nT
// (σ's are the filter's 1σ; attitude in rad; health the engine's flags; the
// innovation and √S of the last scalar magnetometer update that reached the
// filter, NaN before the first.)
// CSV: the same columns with angles in degrees.
// Both are written under `<name>.partial` and renamed by finish()
// (core/partial_file.hpp): a writer destroyed before it, or a process killed,
// leaves no file under the final names.
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "magvis/core/eigen.hpp"
#include "magvis/core/partial_file.hpp"
#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/sample/solution.hpp"

namespace magvis::io {

class SolutionWriter {
 public:
  /// HDF5 at `h5_path`; CSV at `csv_path` keeping every `csv_every`-th row (0: no CSV).
  static Result<std::unique_ptr<SolutionWriter>> create(const std::string& h5_path, const std::string& csv_path,
                                                        std::size_t csv_every);
  /// One row: the solution (its attitude as roll, pitch, yaw; the σ of its
  /// first 9 error states) and the last scalar-magnetometer innovation and
  /// √S beside it (NaN before the first update).
  Result<void> write(const Solution& s, double mag_innovation_nT = std::numeric_limits<double>::quiet_NaN(),
                     double mag_sqrt_s_nT = std::numeric_limits<double>::quiet_NaN());
  /// Flushes and closes both files and renames them to their names; no
  /// write after it.
  Result<void> finish();
  std::size_t rows() const { return rows_; }

 private:
  SolutionWriter(PartialFile p, H5File f, std::unique_ptr<H5RowWriter> w)
      : h5_file_(std::move(p)), file_(std::move(f)), h5_(std::move(w)) {}
  PartialFile h5_file_;
  std::optional<H5File> file_;
  std::unique_ptr<H5RowWriter> h5_;
  PartialOfstream csv_;
  std::size_t csv_every_ = 0, rows_ = 0;
};

}  // namespace magvis::io
