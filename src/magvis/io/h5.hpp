#pragma once
// Thin RAII wrapper over the HDF5 C API (1.10): open a file, read and write
// double datasets of any rank. HDF5 types never leave this module.
// Datasets are row-major (C order): element [i][j][k] of dims (I,J,K) is
// data[(i*J + j)*K + k].
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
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

/// An n-dimensional array of bytes (uint8), e.g. image pixels or binary descriptors.
struct H5Bytes {
  std::vector<std::size_t> dims;
  std::vector<std::uint8_t> data;  ///< row-major
};

class H5RowWriter;
namespace detail {
struct GlobalHeapObjects;  // h5.cpp: the objects a file's global heap collections hold
}

/// Checks the global heap collections of an HDF5 file (where its
/// variable-length strings live) before HDF5 reads any: HDF5 1.10 loops
/// forever or reads past its buffer on a collection whose objects do not tile
/// it. An error names the file and the collection's byte offset; a file that
/// is not HDF5 passes. H5File runs it before its first variable-length read,
/// and then checks every heap ID it is about to hand to HDF5 against the
/// objects the collections hold (HDF5 dereferences a dead one: SEGV).
Result<void> checkHdf5GlobalHeaps(const std::string& path);

/// For an HDF5 file that another HDF5 reader (GDAL's HDF5 and netCDF drivers)
/// is about to open with HDF5's default driver: opens it through magvis's
/// checked driver, walks every object reachable from the root (group B-trees,
/// symbol tables, object headers) and checks the global heaps, so that a
/// corrupt structure is an error here rather than a crash inside HDF5 there
/// (HDF5 1.10.8 copies into NULL on a B-tree child at the undefined
/// address). Every variable-length attribute and dataset value is checked to
/// name a heap object the file holds, of its declared length. A file without
/// the HDF5 signature at byte 0 passes.
Result<void> checkHdf5Structure(const std::string& path);

/// The file starts with HDF5's signature (no user block before it).
bool hasHdf5Signature(const std::string& path);

/// An open HDF5 file. Objects opened from it (an H5RowWriter's dataset) keep the
/// file open inside HDF5 after this object is closed or destroyed: the file is
/// opened with the "weak" close degree, so it is really closed with its last
/// open object.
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
  /// The dimensions of a dataset (empty for a scalar), without reading it.
  Result<std::vector<std::size_t>> shape(const std::string& dataset) const;
  /// Reads a numeric dataset of exactly `count` values (converted to double by
  /// HDF5) into caller memory, e.g. straight into the buffer that works on it.
  /// Another element count is an error naming both.
  Result<void> readInto(const std::string& dataset, double* out, std::size_t count) const;
  /// Reads a 0-d (or one-element) dataset.
  Result<double> readScalar(const std::string& dataset) const;
  /// Reads a string dataset (fixed or variable length, scalar or first element).
  Result<std::string> readString(const std::string& dataset) const;
  /// The dataset or group ("/" is the root) has attribute `name`; an error
  /// for an object whose attribute messages are corrupt.
  Result<bool> hasAttribute(const std::string& object, const std::string& name) const;
  /// Reads a string attribute of a dataset or group; empty optional-like error if absent.
  Result<std::string> readStringAttribute(const std::string& object, const std::string& name) const;
  /// Writes a double dataset, creating intermediate groups.
  Result<void> write(const std::string& dataset, const H5Array& array);
  /// The same from caller memory: `data` holds the product of `dims` values, row-major.
  Result<void> write(const std::string& dataset, const std::vector<std::size_t>& dims, const double* data);
  /// Writes a uint8 dataset (compressed with deflate when it has more than 4096 values).
  Result<void> writeBytes(const std::string& dataset, const H5Bytes& array);
  /// Reads an 8-bit unsigned integer dataset; any other type is an error naming it.
  Result<H5Bytes> readBytes(const std::string& dataset) const;
  /// Writes a scalar variable-length UTF-8 string dataset.
  Result<void> writeString(const std::string& dataset, const std::string& value);
  /// Attaches a UTF-8 string attribute to an existing dataset or group.
  Result<void> writeStringAttribute(const std::string& object, const std::string& name, const std::string& value);
  /// Attaches a scalar double attribute to an existing dataset or group ("/" is
  /// the root). An existing attribute of that name is an error.
  Result<void> writeScalarAttribute(const std::string& object, const std::string& name, double value);
  /// Reads a numeric one-element attribute (converted to double by HDF5).
  Result<double> readScalarAttribute(const std::string& object, const std::string& name) const;
  /// Names of the links (datasets, groups, ...) directly in `group` ("/" or ""
  /// is the root), sorted byte-wise.
  Result<std::vector<std::string>> list(const std::string& group) const;

 private:
  friend class H5RowWriter;
  friend class H5RowReader;
  friend class H5ImageWriter;
  friend class H5ImageReader;
  friend Result<void> checkHdf5Structure(const std::string& path);

  /// The file starts with HDF5's signature (no user block before it).
  bool hasHdf5Signature(const std::string& path);
  H5File(std::string path, std::int64_t id) : path_(std::move(path)), id_(id) {}
  /// Checks the file's global heap collections once, before the first
  /// variable-length string is read (HDF5 1.10 loops forever on some corrupt
  /// ones), and returns the objects they hold.
  Result<std::shared_ptr<const detail::GlobalHeapObjects>> heapsChecked() const;
  std::string path_;
  std::int64_t id_ = -1;  ///< hid_t
  mutable std::shared_ptr<const detail::GlobalHeapObjects> heaps_;
};

/// Streams rows of doubles into a chunked, extendible 2-D dataset of shape
/// (rows, columns): rows are buffered (one chunk, allocated at create; append
/// does not allocate) and written a chunk at a time, so the whole table is never
/// in memory. H5File::read reads the result (dims {rows, columns}).
///
/// The writer holds its own dataset identifier, not the H5File: it keeps
/// working when the H5File is moved, and even after the H5File is closed (HDF5
/// keeps the file open until the dataset is closed, and closes it then).
/// Destroy the writer before the path is opened again to be read back or
/// replaced: while it lives, opening the path with kTruncate fails, and rows
/// still buffered (not flushed) are not in the file.
class H5RowWriter {
 public:
  /// Creates dataset `name` (intermediate groups created) of shape (0, columns),
  /// unlimited rows, chunked by `chunk_rows` rows, in an open, writable file.
  /// Non-empty `column_names` (one per column, no commas) are stored as the
  /// string attribute "columns", comma-separated, on the dataset.
  static Result<H5RowWriter> create(H5File& file, const std::string& name, std::size_t columns,
                                    const std::vector<std::string>& column_names = {}, std::size_t chunk_rows = 4096);
  /// A one-dimensional dataset of shape (rows) (a flat layout's column),
  /// appended one value at a time, chunked by `chunk_rows`.
  static Result<H5RowWriter> createColumn(H5File& file, const std::string& name, std::size_t chunk_rows = 65536);

  H5RowWriter(H5RowWriter&& o) noexcept;
  H5RowWriter& operator=(H5RowWriter&& o) noexcept;  ///< flushes and closes this writer's dataset first
  H5RowWriter(const H5RowWriter&) = delete;
  H5RowWriter& operator=(const H5RowWriter&) = delete;
  /// Flushes (errors are swallowed: call flush() yourself) and closes the dataset.
  ~H5RowWriter();

  /// Appends one row of columns() values. When the buffer is full it is
  /// written first; if that fails the row is not appended.
  Result<void> append(const double* row);
  /// As above; a row whose size is not columns() is an error.
  Result<void> append(const std::vector<double>& row);
  /// Writes the buffered rows (the dataset grows to rows()).
  Result<void> flush();

  std::size_t rows() const { return rows_; }  ///< rows appended so far (written or buffered)
  std::size_t columns() const { return columns_; }
  const std::string& name() const { return name_; }

 private:
  H5RowWriter(std::string where, std::string name, std::int64_t id, std::size_t columns, std::size_t chunk_rows);
  static Result<H5RowWriter> make(H5File& file, const std::string& name, std::size_t columns,
                                  const std::vector<std::string>& column_names, std::size_t chunk_rows, int rank);
  void close() noexcept;

  std::string where_;  ///< "file: dataset 'name'", for errors
  std::string name_;
  std::int64_t id_ = -1;  ///< hid_t of the dataset
  std::size_t columns_ = 0;
  std::size_t chunk_rows_ = 0;
  std::vector<double> buffer_;  ///< chunk_rows_ x columns_, row-major
  std::size_t buffered_ = 0;    ///< rows in buffer_
  std::size_t rows_ = 0;        ///< rows appended
  int rank_ = 2;                ///< 1: a column (createColumn)
};

/// Reads a 2-D numeric dataset of shape (rows, columns) a block of rows at a
/// time (an HDF5 hyperslab), so that a long table is never in memory whole;
/// a 1-D dataset reads as one column. Like H5RowWriter it holds its own
/// dataset identifier.
class H5RowReader {
 public:
  /// Opens `name` in an open file; errors name the file and the dataset (not
  /// found, not numeric, not 1-D or 2-D).
  static Result<H5RowReader> open(const H5File& file, const std::string& name);

  H5RowReader(H5RowReader&& o) noexcept;
  H5RowReader& operator=(H5RowReader&& o) noexcept;
  H5RowReader(const H5RowReader&) = delete;
  H5RowReader& operator=(const H5RowReader&) = delete;
  ~H5RowReader();

  std::size_t rows() const { return rows_; }
  std::size_t columns() const { return columns_; }
  std::size_t rank() const { return rank_; }
  const std::string& where() const { return where_; }  ///< "file: dataset 'name'"
  /// Rows [first, first + count) into `out` (count × columns(), row-major;
  /// resized). A range past the end is an error.
  Result<void> read(std::size_t first, std::size_t count, std::vector<double>& out) const;

 private:
  H5RowReader(std::string where, std::int64_t id, std::size_t rows, std::size_t columns, std::size_t rank)
      : where_(std::move(where)), id_(id), rows_(rows), columns_(columns), rank_(rank) {}
  std::string where_;
  std::int64_t id_ = -1;
  std::size_t rows_ = 0, columns_ = 0, rank_ = 0;
};

/// An 8-bit image (a 2-D uint8 dataset of rows × cols) written and read a
/// block at a time (HDF5 hyperslabs): chunked in square tiles and deflated,
/// so an orthophoto larger than memory is never whole in it. Like
/// H5RowWriter, the writer and the reader hold their own dataset identifier
/// (this base: moved, not copied; closed by the destructor).
class H5ImageDataset {
 public:
  H5ImageDataset(H5ImageDataset&& o) noexcept;
  H5ImageDataset& operator=(H5ImageDataset&& o) noexcept;
  H5ImageDataset(const H5ImageDataset&) = delete;
  H5ImageDataset& operator=(const H5ImageDataset&) = delete;
  ~H5ImageDataset();
  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }
  const std::string& where() const { return where_; }  ///< "file: dataset 'name'"

 protected:
  H5ImageDataset(std::string where, std::int64_t id, std::size_t rows, std::size_t cols)
      : where_(std::move(where)), id_(id), rows_(rows), cols_(cols) {}
  /// An error unless the block lies inside the image and the dataset is open.
  Result<void> checkBlock(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols) const;
  std::string where_;
  std::int64_t id_ = -1;  ///< hid_t of the dataset
  std::size_t rows_ = 0, cols_ = 0;
};

class H5ImageWriter : public H5ImageDataset {
 public:
  /// Creates `name` (intermediate groups created) of rows × cols, chunked in
  /// tiles of chunk_px × chunk_px (cut to the image), deflated. Unwritten
  /// pixels read as 0.
  static Result<H5ImageWriter> create(H5File& file, const std::string& name, std::size_t rows, std::size_t cols,
                                      std::size_t chunk_px = 512);
  /// Writes the block of `rows` × `cols` pixels (row-major) at (r0, c0); a
  /// block not inside the image is an error.
  Result<void> write(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols, const std::uint8_t* px);

 private:
  using H5ImageDataset::H5ImageDataset;
};

class H5ImageReader : public H5ImageDataset {
 public:
  /// Opens `name`; errors name the file and the dataset (not found, not
  /// 8-bit unsigned, not 2-D). `cache_bytes`: HDF5's chunk cache for it.
  static Result<H5ImageReader> open(const H5File& file, const std::string& name, std::size_t cache_bytes = 64u << 20);
  /// The block of `rows` × `cols` pixels at (r0, c0) into `px` (row-major,
  /// rows × cols of room); a block not inside the image is an error.
  Result<void> read(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols, std::uint8_t* px) const;

 private:
  using H5ImageDataset::H5ImageDataset;
};

}  // namespace magvis::io
