#pragma once
// Thin RAII wrapper over the HDF5 C API (1.10): open a file, read and write
// double datasets of any rank. HDF5 types never leave this module.
// Datasets are row-major (C order): element [i][j][k] of dims (I,J,K) is
// data[(i*J + j)*K + k].
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"

namespace magvis::io {

/// An n-dimensional array of doubles read from or written to HDF5.
struct H5Array {
  std::vector<std::size_t> dims;  ///< empty for a scalar
  std::vector<double> data;       ///< row-major
  std::size_t size() const { return data.size(); }
  /// Element at a row-major multi-index; the index count must equal dims.size().
  double at(std::initializer_list<std::size_t> idx) const;
};

class H5File {
 public:
  enum class Mode { kRead, kReadWrite, kTruncate };  ///< read only; modify an existing file; create or truncate
  static Result<H5File> open(const std::string& path, Mode mode = Mode::kRead);

  H5File(H5File&& o) noexcept;
  H5File& operator=(H5File&& o) noexcept;
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  ~H5File();

  const std::string& path() const { return path_; }
  bool has(const std::string& dataset) const;
  /// Reads a numeric dataset (converted to double by HDF5). The error names the
  /// file and dataset.
  Result<H5Array> read(const std::string& dataset) const;
  /// Reads a 0-d (or one-element) dataset.
  Result<double> readScalar(const std::string& dataset) const;
  /// Reads a string dataset (fixed or variable length, scalar or first element).
  Result<std::string> readString(const std::string& dataset) const;
  /// Reads a string attribute of a dataset or group; empty optional-like error if absent.
  Result<std::string> readStringAttribute(const std::string& object, const std::string& name) const;
  /// Writes a double dataset, creating intermediate groups.
  Result<void> write(const std::string& dataset, const H5Array& array);
  /// Writes a scalar variable-length UTF-8 string dataset.
  Result<void> writeString(const std::string& dataset, const std::string& value);
  /// Attaches a UTF-8 string attribute to an existing dataset or group.
  Result<void> writeStringAttribute(const std::string& object, const std::string& name,
                                    const std::string& value);

 private:
  H5File(std::string path, std::int64_t id) : path_(std::move(path)), id_(id) {}
  std::string path_;
  std::int64_t id_ = -1;  ///< hid_t
};

}  // namespace magvis::io
