#include "magvis/io/h5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <map>
#include <cstring>
#include <fstream>
#include <utility>

#include "magvis/core/assert.hpp"
#include "magvis/io/h5_checked_driver.hpp"

namespace magvis::io {

static_assert(sizeof(hid_t) == sizeof(std::int64_t), "identifiers are stored as std::int64_t");

namespace {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), closer_(o.closer_) {}
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  hid_t release() { return std::exchange(id_, -1); }

 private:
  hid_t id_;
  herr_t (*closer_)(hid_t);
};

// HDF5 prints an error stack to stderr by default; errors are reported
// through Result instead.
void silenceHdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

// A dataset's declared element count, checked before it is allocated: the
// dataspace is a few bytes of the file and may declare 10^11 values that are
// not there (or only HDF5's fill value). Stored data come from the file's
// bytes, deflated at most 1032:1, so more than kMaxValuesPerFileByte values
// per byte of the file is refused; the element count may not overflow.
constexpr double kMaxValuesPerFileByte = 1100.0;

Result<std::size_t> declaredCount(hid_t file, const std::vector<hsize_t>& dims, const std::string& where) {
  double n = 1.0;
  std::size_t count = 1;
  for (hsize_t d : dims) {
    n *= static_cast<double>(d);
    count *= static_cast<std::size_t>(d);
  }
  hsize_t file_bytes = 0;
  if (H5Fget_filesize(file, &file_bytes) < 0) return Error{where + ": cannot read the file's size"};
  if (n > kMaxValuesPerFileByte * static_cast<double>(file_bytes)) {
    std::string shape;
    for (hsize_t d : dims) shape += (shape.empty() ? "" : " x ") + std::to_string(d);
    return Error{where + " declares " + shape + " values, more than a file of " + std::to_string(file_bytes) +
                 " bytes holds"};
  }
  return count;
}

// Objects are created without access/modification times (HDF5 stores them by
// default), so that the same content always gives a bit-identical file.
hid_t untimedDatasetPlist() {
  const hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  if (p >= 0) H5Pset_obj_track_times(p, 0);
  return p;
}

// Creates the missing parent groups of `path`, untimed.
bool createParents(hid_t file, const std::string& path) {
  for (std::size_t pos = path.find('/', 1); pos != std::string::npos; pos = path.find('/', pos + 1)) {
    const std::string g = path.substr(0, pos);
    const htri_t e = H5Lexists(file, g.c_str(), H5P_DEFAULT);
    if (e > 0) continue;
    if (e < 0) return false;
    Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_obj_track_times(gcpl.get(), 0);
    Handle gr(H5Gcreate2(file, g.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!gr.valid()) return false;
  }
  return true;
}

}  // namespace

double H5Array::at(std::initializer_list<std::size_t> idx) const {
  MAGVIS_ASSERT(idx.size() == dims.size(), "index rank differs from the array's");
  std::size_t flat = 0;
  std::size_t k = 0;
  for (std::size_t i : idx) {
    MAGVIS_ASSERT(i < dims[k], "index out of range");
    flat = flat * dims[k++] + i;
  }
  return data[flat];
}

namespace {

// Why the last HDF5 call failed, from the innermost entry of HDF5's error
// stack: the operating system's message when the file driver has one
// ("No such file or directory"), else HDF5's ("file signature not found").
std::string hdf5Reason() {
  std::string desc;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
        if (n == 0 && e && e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &desc);
  const std::string key = "error message = '";
  const std::size_t a = desc.find(key);
  if (a != std::string::npos) {
    const std::size_t b = desc.find('\'', a + key.size());
    if (b != std::string::npos) return desc.substr(a + key.size(), b - a - key.size());
  }
  return desc.empty() ? "no reason given by HDF5" : desc;
}

}  // namespace

Result<H5File> H5File::open(const std::string& path, Mode mode) {
  silenceHdf5();
  // Weak close degree (the default of the sec2 driver, made explicit): H5Fclose
  // leaves the file open while objects opened from it (an H5RowWriter's
  // dataset) are, and the last of them closes it.
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // Files are read through the checked driver (h5_checked_driver.hpp): HDF5's
  // own sec2 driver and metadata accumulator crash on some corrupt addresses.
  if (mode == Mode::kRead && detail::checkedReadDriver() >= 0)
    H5Pset_driver(fapl.get(), detail::checkedReadDriver(), nullptr);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_WEAK);
  hid_t id = mode == Mode::kRead        ? H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get())
             : mode == Mode::kReadWrite ? H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get())
                                        : H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (id < 0) {
    return Error{path + ": cannot " + (mode == Mode::kTruncate ? "create" : "open") + " HDF5 file (" + hdf5Reason() +
                 ")"};
  }
  return H5File(path, id);
}

H5File::H5File(H5File&& o) noexcept
    : path_(std::move(o.path_)), id_(std::exchange(o.id_, -1)), heaps_(std::move(o.heaps_)) {}

H5File& H5File::operator=(H5File&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) H5Fclose(static_cast<hid_t>(id_));
    path_ = std::move(o.path_);
    id_ = std::exchange(o.id_, -1);
    heaps_ = std::move(o.heaps_);
  }
  return *this;
}

H5File::~H5File() {
  if (id_ >= 0) H5Fclose(static_cast<hid_t>(id_));
}

bool H5File::has(const std::string& dataset) const {
  // H5Lexists must be called for each path component.
  std::size_t pos = 0;
  while (true) {
    pos = dataset.find('/', pos + 1);
    const std::string part = dataset.substr(0, pos);
    if (!part.empty() && part != "/" && H5Lexists(static_cast<hid_t>(id_), part.c_str(), H5P_DEFAULT) <= 0) {
      return false;
    }
    if (pos == std::string::npos) return true;
  }
}

namespace {

// The largest stored numeric element HDF5 defines (a 128-bit float or
// integer), and the largest chunk a reader accepts: HDF5 allocates a chunk
// (and a type-conversion buffer) as large as the file declares before reading
// it, and a few fuzzed bytes declare gigabytes. magvis writes chunks of at most
// a few MiB; h5py and HDF5.jl aim for 1 MiB.
constexpr std::size_t kMaxElementBytes = 16;
constexpr double kMaxReadChunkBytes = 256.0 * 1024 * 1024;

// A dataset opened for reading: its identifier, stored type and dataspace and
// its dimensions, after the checks every reader makes before HDF5 allocates
// on the file's word: the element size and, for a chunked dataset, the
// chunk's size in bytes.
struct OpenDataset {
  Handle d, t, s;
  std::vector<hsize_t> dims;
};

Result<OpenDataset> openDataset(hid_t file, bool exists, const std::string& dataset, const std::string& where) {
  if (!exists) return Error{where + " not found"};
  Handle d(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return Error{where + " cannot be opened"};
  Handle t(H5Dget_type(d.get()), H5Tclose);
  Handle s(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  if (!t.valid() || rank < 0) return Error{where + ": cannot read its type or shape"};
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
  const H5T_class_t cls = H5Tget_class(t.get());
  const std::size_t element = H5Tget_size(t.get());
  if ((cls == H5T_FLOAT || cls == H5T_INTEGER || cls == H5T_ENUM) && element > kMaxElementBytes)
    return Error{where + " declares numbers of " + std::to_string(element) + " bytes (at most " +
                 std::to_string(kMaxElementBytes) + ")"};
  Handle dcpl(H5Dget_create_plist(d.get()), H5Pclose);
  const H5D_layout_t layout = dcpl.valid() ? H5Pget_layout(dcpl.get()) : H5D_LAYOUT_ERROR;
  // A compact or contiguous dataset of fixed-size values stores exactly its values; a storage
  // size that differs is a corrupt layout (HDF5 1.10 copies past its buffer
  // reading one: found by fuzz_flight_flat). Contiguous storage never
  // written has size 0 and reads as the fill value.
  const bool fixed_size = H5Tis_variable_str(t.get()) <= 0 && H5Tdetect_class(t.get(), H5T_VLEN) <= 0;
  if (fixed_size && (layout == H5D_COMPACT || layout == H5D_CONTIGUOUS)) {
    const hssize_t n = H5Sget_simple_extent_npoints(s.get());
    const double expected = static_cast<double>(n) * static_cast<double>(element);
    const hsize_t stored_bytes = H5Dget_storage_size(d.get());
    const auto stored = static_cast<double>(stored_bytes);
    if (n < 0 || ((layout == H5D_COMPACT || stored_bytes > 0) && stored != expected))
      return Error{where + " is corrupt: its " + (layout == H5D_COMPACT ? "compact" : "contiguous") +
                   " storage holds " + std::to_string(static_cast<unsigned long long>(stored_bytes)) + " bytes for " +
                   std::to_string(n) + " values of " + std::to_string(element) + " bytes"};
  }
  if (layout == H5D_CHUNKED) {
    std::vector<hsize_t> chunk(static_cast<std::size_t>(std::max(rank, 1)), 0);
    const int crank = H5Pget_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    double bytes = static_cast<double>(element);
    for (int k = 0; k < crank && k < static_cast<int>(chunk.size()); ++k)
      bytes *= static_cast<double>(chunk[static_cast<std::size_t>(k)]);
    if (crank < 0 || bytes > kMaxReadChunkBytes) {
      std::string shape;
      for (int k = 0; k < crank && k < static_cast<int>(chunk.size()); ++k)
        shape += (shape.empty() ? "" : " x ") + std::to_string(chunk[static_cast<std::size_t>(k)]);
      return Error{where + " is stored in chunks of " + (shape.empty() ? std::string("?") : shape) + " values of " +
                   std::to_string(element) + " bytes (at most 256 MiB a chunk)"};
    }
  }
  return OpenDataset{std::move(d), std::move(t), std::move(s), std::move(dims)};
}

}  // namespace

Result<H5Array> H5File::read(const std::string& dataset) const {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  auto o = openDataset(static_cast<hid_t>(id_), has(dataset), dataset, where);
  if (!o) return o.error();
  const H5T_class_t cls = H5Tget_class(o->t.get());
  // Booleans written by Julia's HDF5.jl are an enum over int8 (FALSE = 0,
  // TRUE = 1); they are read as their integer values.
  const bool is_enum = cls == H5T_ENUM;
  if (cls != H5T_FLOAT && cls != H5T_INTEGER && !is_enum) return Error{where + " is not numeric"};
  auto count = declaredCount(static_cast<hid_t>(id_), o->dims, where);
  if (!count) return count.error();
  H5Array a;
  for (hsize_t n : o->dims) a.dims.push_back(static_cast<std::size_t>(n));
  a.data.resize(*count);
  if (a.data.empty()) return a;
  if (is_enum) {
    Handle base(H5Tget_super(o->t.get()), H5Tclose);
    if (H5Tget_class(base.get()) != H5T_INTEGER || H5Tget_size(base.get()) > 8) {
      return Error{where + " is an enum over a non-integer type"};
    }
    // Read the raw enum values (stored as the base integer type), then widen
    // them in place; the buffer is sized for the wider type as H5Tconvert needs.
    std::vector<long long> buf(a.data.size());
    Handle mem(H5Tcopy(o->t.get()), H5Tclose);
    if (H5Dread(o->d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0 ||
        H5Tconvert(base.get(), H5T_NATIVE_LLONG, a.data.size(), buf.data(), nullptr, H5P_DEFAULT) < 0) {
      return Error{where + ": read failed"};
    }
    for (std::size_t k = 0; k < buf.size(); ++k) a.data[k] = static_cast<double>(buf[k]);
    return a;
  }
  if (H5Dread(o->d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data()) < 0) {
    return Error{where + ": read failed"};
  }
  return a;
}

Result<std::vector<std::size_t>> H5File::shape(const std::string& dataset) const {
  auto o = openDataset(static_cast<hid_t>(id_), has(dataset), dataset, path_ + ": dataset '" + dataset + "'");
  if (!o) return o.error();
  return std::vector<std::size_t>(o->dims.begin(), o->dims.end());
}

Result<void> H5File::readInto(const std::string& dataset, double* out, std::size_t count) const {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  auto o = openDataset(static_cast<hid_t>(id_), has(dataset), dataset, where);
  if (!o) return o.error();
  const H5T_class_t cls = H5Tget_class(o->t.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) return Error{where + " is not numeric"};
  const hssize_t n = H5Sget_simple_extent_npoints(o->s.get());
  if (n < 0) return Error{where + ": cannot read its shape"};
  if (static_cast<std::size_t>(n) != count) {
    return Error{where + " has " + std::to_string(n) + " values, expected " + std::to_string(count)};
  }
  if (count > 0 && H5Dread(o->d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    return Error{where + ": read failed"};
  }
  return {};
}

Result<double> H5File::readScalar(const std::string& dataset) const {
  auto a = read(dataset);
  if (!a) return a.error();
  if (a->size() != 1) {
    return Error{path_ + ": dataset '" + dataset + "' has " + std::to_string(a->size()) +
                 " elements, expected a scalar"};
  }
  return a->data[0];
}

namespace detail {
// The live objects of a file's global heap collections, by the absolute byte
// offset of their collection and their index: their sizes in bytes.
struct GlobalHeapObjects {
  std::uint64_t base = 0;         // the superblock's offset: addresses in the file are relative to it
  std::size_t address_bytes = 8;  // the superblock's size of offsets
  std::map<std::pair<std::uint64_t, std::uint32_t>, std::uint64_t> size;
};
}  // namespace detail

namespace {

// The superblock's base address and sizes of offsets and lengths (at 0, 512,
// 1024, ...; bytes 13 and 14 in versions 0 and 1, 9 and 10 in 2 and 3).
struct SuperblockSizes {
  std::uint64_t base = 0;
  std::size_t offsets = 0, lengths = 0;
};

SuperblockSizes superblockSizes(const std::string& path) {
  SuperblockSizes s;
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  const auto file_bytes = in ? static_cast<std::uint64_t>(in.tellg()) : 0;
  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  for (std::uint64_t at = 0; at + 16 <= file_bytes; at = at == 0 ? 512 : at * 2) {
    unsigned char sb[16];
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(reinterpret_cast<char*>(sb), sizeof sb) || std::memcmp(sb, kSignature, 8) != 0) continue;
    s.base = at;
    s.offsets = sb[8] <= 1 ? sb[13] : sb[9];
    s.lengths = sb[8] <= 1 ? sb[14] : sb[10];
    break;
  }
  return s;
}

// The global heap collections of an HDF5 file (where variable-length strings
// live), walked with bounds before HDF5 reads any of them. HDF5 1.10 decodes
// a collection by stepping from object to object by the sizes the file
// declares: a size of 0 makes that walk loop forever, and a size past the
// collection makes it read past its buffer (both found by fuzzing). A
// collection ("GCOL", version 1, then its size) whose objects do not tile it
// exactly is refused here, naming its offset. Candidates are found by their
// signature; one declaring more bytes than the file has after it is not
// walked (HDF5 refuses to read it), which also keeps data that happen to
// spell "GCOL" from being mistaken for a collection. The objects found are
// returned, for the heap IDs to be checked against (checkHeapIds).
Result<detail::GlobalHeapObjects> walkGlobalHeaps(const std::string& path) {
  detail::GlobalHeapObjects objects;
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be read"};
  in.seekg(0, std::ios::end);
  const auto file_bytes = static_cast<std::uint64_t>(in.tellg());
  const auto readAt = [&](std::uint64_t at, std::size_t n, unsigned char* out) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    return static_cast<bool>(in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)));
  };
  const SuperblockSizes sb = superblockSizes(path);
  objects.base = sb.base;
  objects.address_bytes = sb.offsets;
  const std::size_t lengths = sb.lengths;
  if (lengths != 2 && lengths != 4 && lengths != 8) return objects;  // HDF5 refused such a file at open
  const auto decode = [&](const unsigned char* p) {
    std::uint64_t v = 0;
    for (std::size_t k = lengths; k-- > 0;) v = (v << 8) | p[k];
    return v;
  };
  const std::uint64_t header = 8 + lengths, object_header = 8 + lengths;
  std::vector<unsigned char> block(std::size_t{1} << 20);
  std::vector<unsigned char> heap;
  for (std::uint64_t base = 0; base < file_bytes;) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(block.size(), file_bytes - base));
    if (!readAt(base, n, block.data())) return Error{path + ": cannot be read"};
    std::uint64_t next = base + (n > 4 ? n - 4 : n);  // the next block overlaps by 4 bytes
    for (std::size_t i = 0; i + 5 <= n; ++i) {
      // glibc's memmem: the whole file is searched once per file read.
      const void* hit = ::memmem(block.data() + i, n - i, "GCOL\x01", 5);
      if (!hit) break;
      i = static_cast<std::size_t>(static_cast<const unsigned char*>(hit) - block.data());
      const std::uint64_t at = base + i;
      unsigned char hb[16];
      if (at + header > file_bytes || !readAt(at, header, hb)) continue;
      const std::uint64_t size = decode(hb + 8);
      if (size > file_bytes - at || size < header) continue;
      heap.resize(static_cast<std::size_t>(size));
      if (!readAt(at, heap.size(), heap.data())) return Error{path + ": cannot be read"};
      std::vector<std::pair<std::uint32_t, std::uint64_t>> found;
      for (std::uint64_t p = header; p < size;) {
        if (p + object_header > size) break;  // a tail too short for an object: free space
        const unsigned idx = heap[p] | (static_cast<unsigned>(heap[p + 1]) << 8);
        const std::uint64_t object = decode(&heap[p + 8]);
        const std::uint64_t need = idx > 0 ? object_header + ((object + 7) & ~std::uint64_t{7}) : object;
        if (need == 0 || object > size || need > size - p)
          return Error{path + ": corrupt global heap collection at byte " + std::to_string(at) + " (object " +
                       std::to_string(idx) + " at byte " + std::to_string(at + p) + " declares " +
                       std::to_string(object) + " bytes in a collection of " + std::to_string(size) + ")"};
        if (idx > 0) found.emplace_back(idx, object);
        p += need;
      }
      for (const auto& [idx, bytes] : found) objects.size[{at, idx}] = bytes;
      // A valid collection is not searched again for signatures.
      if (at + size > next) next = at + size;
      if (at + size > base + n) break;
      i = static_cast<std::size_t>(at + size - base) - 1;
    }
    if (next <= base) next = base + 1;
    base = next;
  }
  return objects;
}

// A variable-length value as HDF5 stores it: its element count, then the heap
// ID (the collection's address, the object's index). HDF5 1.10 hands the ID to
// H5HG_read unchecked: an index the collection does not hold is dereferenced
// (SEGV, found by fuzzing), and an object longer than the declared count is
// copied past the buffer sized by that count. The stored form is read by a
// conversion to an opaque type of the same size, registered here, that leaves
// the bytes as they are; nothing of the heap is read.
constexpr const char* kRawHeapIdTag = "magvis: stored variable-length value";

herr_t keepStoredBytes(hid_t src, hid_t dst, H5T_cdata_t* cdata, std::size_t, std::size_t, std::size_t, void*, void*,
                       hid_t) {
  if (cdata->command != H5T_CONV_INIT) return 0;  // converting in place to the same bytes; nothing to free
  cdata->need_bkg = H5T_BKG_NO;
  char* tag = H5Tget_tag(dst);
  const bool ours = tag && std::strcmp(tag, kRawHeapIdTag) == 0 && H5Tget_size(src) == H5Tget_size(dst);
  if (tag) H5free_memory(tag);
  return ours ? 0 : -1;
}

void registerStoredBytesConversion() {
  static const bool done = [] {
    Handle vlen(H5Tvlen_create(H5T_NATIVE_UCHAR), H5Tclose);
    Handle opaque(H5Tcreate(H5T_OPAQUE, 1), H5Tclose);
    H5Tregister(H5T_PERS_SOFT, "magvis stored bytes", vlen.get(), opaque.get(), keepStoredBytes);
    return true;
  }();
  (void)done;
}

// Checks the `n` stored variable-length values of file type `t` (a string or
// a sequence of `element_bytes`-byte elements) read by `reader(mem_type,
// buffer)`: each must name a heap object the file holds, of the declared
// count's size.
template <typename ReadFn>
Result<void> checkHeapIds(const detail::GlobalHeapObjects& heaps, std::size_t n, std::size_t element_bytes,
                          ReadFn reader, const std::string& where) {
  registerStoredBytesConversion();
  const std::size_t a = heaps.address_bytes;
  if (a < 2 || a > 8) return Error{where + ": the file declares " + std::to_string(a) + "-byte addresses"};
  const std::size_t id_bytes = 8 + a;
  Handle raw(H5Tcreate(H5T_OPAQUE, id_bytes), H5Tclose);
  H5Tset_tag(raw.get(), kRawHeapIdTag);
  std::vector<unsigned char> buf(n * id_bytes);
  if (reader(raw.get(), buf.data()) < 0) return Error{where + ": its stored values cannot be read"};
  const auto le = [](const unsigned char* p, std::size_t bytes) {
    std::uint64_t v = 0;
    for (std::size_t k = bytes; k-- > 0;) v = (v << 8) | p[k];
    return v;
  };
  for (std::size_t k = 0; k < n; ++k) {
    const unsigned char* p = &buf[k * id_bytes];
    const std::uint64_t count = le(p, 4), address = le(p + 4, a), index = le(p + 4 + a, 4);
    if (address == 0) continue;  // a null value: HDF5 reads nothing
    const auto it = heaps.size.find({heaps.base + address, static_cast<std::uint32_t>(index)});
    if (it == heaps.size.end())
      return Error{where + " names global heap object " + std::to_string(index) + " of a collection at byte " +
                   std::to_string(heaps.base + address) + ", which the file does not hold (value " + std::to_string(k) +
                   ")"};
    if (static_cast<double>(count) * static_cast<double>(element_bytes) != static_cast<double>(it->second))
      return Error{where + " declares " + std::to_string(count) + " elements of " + std::to_string(element_bytes) +
                   " bytes for a heap object of " + std::to_string(it->second) + " bytes (value " + std::to_string(k) +
                   ")"};
  }
  return {};
}

// Type `t` holds variable-length data (strings or sequences), at any depth.
bool holdsVariableLength(hid_t t) {
  if (H5Tis_variable_str(t) > 0) return true;
  switch (H5Tget_class(t)) {
    case H5T_VLEN: return true;
    case H5T_ARRAY: {
      Handle base(H5Tget_super(t), H5Tclose);
      return holdsVariableLength(base.get());
    }
    case H5T_COMPOUND: {
      const int members = H5Tget_nmembers(t);
      for (int m = 0; m < members; ++m) {
        Handle mt(H5Tget_member_type(t, static_cast<unsigned>(m)), H5Tclose);
        if (holdsVariableLength(mt.get())) return true;
      }
      return false;
    }
    default: return false;
  }
}

// The element size of a variable-length type whose stored values can be
// checked (1 for a string; a sequence of elements that hold no
// variable-length data), 0 for a type that holds none, or an error for
// variable-length data nested in another type.
Result<std::size_t> variableLengthElementBytes(hid_t t, const std::string& where) {
  if (H5Tis_variable_str(t) > 0) return std::size_t{1};
  if (H5Tget_class(t) == H5T_VLEN) {
    Handle base(H5Tget_super(t), H5Tclose);
    if (!holdsVariableLength(base.get())) return H5Tget_size(base.get());
  }
  if (!holdsVariableLength(t)) return std::size_t{0};
  return Error{where + " holds variable-length data inside a compound, array or sequence (magvis does not read it)"};
}

// The attribute messages of an object header, checked with bounds before
// HDF5 decodes any (HDF5 1.10.8's attribute decoder copies the values by the
// size the datatype and dataspace declare, past the end of the message: a
// heap overflow, found by fuzz_map_h5). The header is read as the HDF5 file
// format specification lays it out (version 1: a 16-byte prefix, then
// 8-byte message headers; version 2: "OHDR", then 4- or 6-byte message
// headers; continuation messages point to further chunks, "OCHK" in version
// 2). Each attribute message (version 1 to 3) must hold its name (with its
// NUL), datatype, dataspace and as many bytes of values as the datatype's
// size times the dataspace's element count. A datatype or dataspace shared
// from elsewhere is not sized here.
class HeaderReader {
 public:
  HeaderReader(const std::string& path, std::uint64_t base, std::size_t offsets, std::size_t lengths)
      : path_(path), in_(path, std::ios::binary), base_(base), offsets_(offsets), lengths_(lengths) {
    in_.seekg(0, std::ios::end);
    file_bytes_ = in_ ? static_cast<std::uint64_t>(in_.tellg()) : 0;
  }

  Result<void> check(std::uint64_t address, const std::string& object) {
    object_ = object;
    const std::uint64_t at = base_ + address;
    unsigned char prefix[16] = {};
    if (at > file_bytes_ || file_bytes_ - at < 16 || !readAt(at, 16, prefix))
      return corrupt("its header at byte " + std::to_string(at) + " is past the end of the file");
    std::vector<std::pair<std::uint64_t, std::uint64_t>> chunks;  // messages' [from, to)
    bool v2 = std::memcmp(prefix, "OHDR", 4) == 0;
    if (v2) {
      if (prefix[4] != 2) return corrupt("its header version is " + std::to_string(prefix[4]));
      const unsigned flags = prefix[5];
      std::uint64_t p = 6 + ((flags & 0x20) ? 16 : 0) + ((flags & 0x10) ? 4 : 0);
      const std::size_t width = std::size_t{1} << (flags & 3);
      unsigned char size[8] = {};
      if (!readAt(at + p, width, size)) return corrupt("its header is cut short");
      p += width;
      const std::uint64_t chunk0 = le(size, width);
      if (chunk0 > file_bytes_ - at - p) return corrupt("its first header chunk runs past the end of the file");
      chunks.emplace_back(at + p, at + p + chunk0);
      creation_order_ = (flags & 0x04) != 0;
    } else {
      if (prefix[0] != 1) return corrupt("its header version is " + std::to_string(prefix[0]));
      const std::uint64_t size = le(prefix + 8, 4);
      if (size > file_bytes_ - at - 16) return corrupt("its header runs past the end of the file");
      chunks.emplace_back(at + 16, at + 16 + size);
    }
    std::vector<unsigned char> bytes;
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      if (c >= 256) return corrupt("its header has more than 256 continuation chunks");
      const auto [from, to] = chunks[c];
      if (to - from > (std::uint64_t{64} << 20)) return corrupt("a header chunk declares over 64 MiB");
      bytes.resize(static_cast<std::size_t>(to - from));
      if (!bytes.empty() && !readAt(from, bytes.size(), bytes.data())) return corrupt("a header chunk is cut short");
      std::size_t p = 0, end = bytes.size();
      if (v2 && c > 0) {  // "OCHK", messages, checksum
        if (end < 8 || std::memcmp(bytes.data(), "OCHK", 4) != 0)
          return corrupt("a continuation chunk at byte " + std::to_string(from) + " has no OCHK signature");
        p = 4;
      }
      // A continuation chunk's length holds its checksum; chunk 0's size
      // does not (the checksum follows it).
      if (v2 && c > 0) end -= 4;
      const std::size_t head = v2 ? (creation_order_ ? 6 : 4) : 8;
      while (end - p >= head) {
        const unsigned type = v2 ? bytes[p] : static_cast<unsigned>(le(&bytes[p], 2));
        const std::size_t size = static_cast<std::size_t>(le(&bytes[p + (v2 ? 1 : 2)], 2));
        p += head;
        if (size > end - p)
          return corrupt("a header message of type " + std::to_string(type) + " declares " + std::to_string(size) +
                         " bytes, " + std::to_string(end - p) + " are left in its chunk");
        const unsigned char* m = &bytes[p];
        if (type == 0x10) {  // continuation: offset, length
          if (size < offsets_ + lengths_) return corrupt("a continuation message is too short");
          const std::uint64_t offset = le(m, offsets_), length = le(m + offsets_, lengths_);
          if (offset > file_bytes_ || base_ + offset > file_bytes_ || length > file_bytes_ - base_ - offset)
            return corrupt("a continuation chunk runs past the end of the file");
          chunks.emplace_back(base_ + offset, base_ + offset + length);
        } else if (type == 0x0C) {
          if (auto r = attribute(m, size); !r) return r;
        }
        p += size;
      }
    }
    return {};
  }

 private:
  static std::uint64_t le(const unsigned char* p, std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t k = n; k-- > 0;) v = (v << 8) | p[k];
    return v;
  }
  bool readAt(std::uint64_t at, std::size_t n, unsigned char* out) {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(at));
    return static_cast<bool>(in_.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)));
  }
  Error corrupt(const std::string& why) const {
    return Error{path_ + ": a corrupt HDF5 file (object '" + object_ + "': " + why + ")"};
  }
  static std::size_t padded(std::size_t n, bool pad) { return pad ? (n + 7) & ~std::size_t{7} : n; }

  Result<void> attribute(const unsigned char* m, std::size_t size) {
    if (size < 8) return corrupt("an attribute message of " + std::to_string(size) + " bytes");
    const unsigned version = m[0], flags = m[1];
    if (version < 1 || version > 3) return corrupt("an attribute message of version " + std::to_string(version));
    const std::size_t name = le(m + 2, 2), dt = le(m + 4, 2), ds = le(m + 6, 2);
    const bool pad = version == 1;
    const std::size_t off = version == 3 ? 9 : 8;
    const double fields = static_cast<double>(off) + static_cast<double>(padded(name, pad)) +
                          static_cast<double>(padded(dt, pad)) + static_cast<double>(padded(ds, pad));
    if (fields > static_cast<double>(size))
      return corrupt("an attribute message of " + std::to_string(size) + " bytes declares a name of " +
                     std::to_string(name) + ", a datatype of " + std::to_string(dt) + " and a dataspace of " +
                     std::to_string(ds) + " bytes");
    const unsigned char* n = m + off;
    if (name == 0 || std::memchr(n, '\0', name) == nullptr)
      return corrupt("an attribute's name is not terminated within its " + std::to_string(name) + " bytes");
    const std::string attr(reinterpret_cast<const char*>(n));
    if ((flags & 0x03) != 0) return {};  // a shared datatype or dataspace: sized where it lives
    const unsigned char* t = n + padded(name, pad);
    const unsigned char* sp = t + padded(dt, pad);
    if (dt < 8) return corrupt("attribute '" + attr + "' has a datatype of " + std::to_string(dt) + " bytes");
    const unsigned cls = t[0] & 0x0f;
    const double element = cls == 9 ? static_cast<double>(4 + offsets_ + 4) : static_cast<double>(le(t + 4, 4));
    // The dataspace: version 1 (dims from byte 8) or 2 (byte 4, its type at byte 3: 2 = null).
    if (ds < 4) return corrupt("attribute '" + attr + "' has a dataspace of " + std::to_string(ds) + " bytes");
    const unsigned ds_version = sp[0], rank = sp[1];
    const std::size_t dims_at = ds_version == 1 ? 8 : 4;
    double count = 1.0;
    if (ds_version == 2 && sp[3] == 2) count = 0.0;
    if (dims_at + static_cast<std::size_t>(rank) * lengths_ > ds)
      return corrupt("attribute '" + attr + "' declares " + std::to_string(rank) + " dimensions in a dataspace of " +
                     std::to_string(ds) + " bytes");
    for (unsigned k = 0; k < rank; ++k) count *= static_cast<double>(le(sp + dims_at + k * lengths_, lengths_));
    const double values = count * element, left = static_cast<double>(size) - fields;
    if (values > left)
      return corrupt("attribute '" + attr + "' declares " +
                     std::to_string(static_cast<unsigned long long>(std::min(values, 1.8e19))) +
                     " bytes of values, its message holds " + std::to_string(static_cast<std::size_t>(left)));
    return {};
  }

  std::string path_, object_;
  std::ifstream in_;
  std::uint64_t base_ = 0, file_bytes_ = 0;
  std::size_t offsets_ = 8, lengths_ = 8;
  bool creation_order_ = false;
};

Result<void> checkHeaderAttributes(const std::string& path, hid_t loc, const std::string& object) {
  const SuperblockSizes sb = superblockSizes(path);
  const auto valid = [](std::size_t n) { return n == 2 || n == 4 || n == 8; };
  if (!valid(sb.offsets) || !valid(sb.lengths)) return {};  // HDF5 refused such a file at open
  H5O_info_t info;
  if (H5Oget_info_by_name2(loc, object.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
    return Error{path + ": '" + object + "' cannot be opened (" + hdf5Reason() + ")"};
  return HeaderReader(path, sb.base, sb.offsets, sb.lengths).check(info.addr, object);
}

}  // namespace

Result<void> checkHdf5GlobalHeaps(const std::string& path) {
  auto r = walkGlobalHeaps(path);
  if (!r) return r.error();
  return {};
}

bool hasHdf5Signature(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  return in.read(sig, sizeof sig) && std::memcmp(sig, "\x89HDF\r\n\x1a\n", 8) == 0;
}

namespace {
// What the structure check's visit carries from object to object.
struct StructureVisit {
  const detail::GlobalHeapObjects* heaps;
  hid_t file;
  std::string path;
  std::string object;
  Result<void> result;
};

constexpr std::size_t kMaxCheckedValues = std::size_t{1} << 22;

herr_t checkAttributeHeapIds(hid_t loc, const char* name, const H5A_info_t*, void* data) {
  auto& v = *static_cast<StructureVisit*>(data);
  const std::string where = v.path + ": attribute '" + name + "' of '" + v.object + "'";
  Handle a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Handle t(H5Aget_type(a.get()), H5Tclose);
  Handle sp(H5Aget_space(a.get()), H5Sclose);
  if (!a.valid() || !t.valid() || !sp.valid()) {
    v.result = Error{where + " cannot be opened (" + hdf5Reason() + ")"};
    return -1;
  }
  auto bytes = variableLengthElementBytes(t.get(), where);
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  if (bytes && *bytes > 0 && n > 0 && static_cast<std::size_t>(n) <= kMaxCheckedValues) {
    v.result = checkHeapIds(
        *v.heaps, static_cast<std::size_t>(n), *bytes, [&](hid_t mt, void* buf) { return H5Aread(a.get(), mt, buf); },
        where);
  } else if (!bytes) {
    v.result = bytes.error();
  } else if (*bytes > 0 && n > 0) {
    v.result = Error{where + " holds " + std::to_string(n) + " variable-length values (magvis checks at most " +
                     std::to_string(kMaxCheckedValues) + ")"};
  }
  return v.result ? 0 : -1;
}

herr_t checkObjectHeapIds(hid_t root, const char* name, const H5O_info_t* info, void* data) {
  auto& v = *static_cast<StructureVisit*>(data);
  v.object = std::strcmp(name, ".") == 0 ? "/" : "/" + std::string(name);
  // The attribute messages with bounds before HDF5 decodes them.
  if (auto r = checkHeaderAttributes(v.path, root, name); !r) {
    v.result = r.error();
    return -1;
  }
  Handle o(H5Oopen(root, name, H5P_DEFAULT), H5Oclose);
  if (!o.valid()) {
    v.result = Error{v.path + ": '" + v.object + "' cannot be opened (" + hdf5Reason() + ")"};
    return -1;
  }
  if (H5Aiterate2(o.get(), H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, checkAttributeHeapIds, &v) < 0) {
    if (v.result)
      v.result = Error{v.path + ": the attributes of '" + v.object + "' cannot be read (" + hdf5Reason() + ")"};
    return -1;
  }
  if (info->type != H5O_TYPE_DATASET) return 0;
  const std::string where = v.path + ": dataset '" + v.object + "'";
  Handle t(H5Dget_type(o.get()), H5Tclose);
  auto bytes = variableLengthElementBytes(t.get(), where);
  if (!bytes) {
    v.result = bytes.error();
    return -1;
  }
  if (*bytes == 0) return 0;
  auto d = openDataset(root, true, name, where);
  if (!d) {
    v.result = d.error();
    return -1;
  }
  auto count = declaredCount(v.file, d->dims, where);
  if (!count) {
    v.result = count.error();
    return -1;
  }
  if (*count > kMaxCheckedValues) {
    v.result = Error{where + " holds " + std::to_string(*count) + " variable-length values (magvis checks at most " +
                     std::to_string(kMaxCheckedValues) + ")"};
    return -1;
  }
  if (*count == 0) return 0;
  v.result = checkHeapIds(
      *v.heaps, *count, *bytes,
      [&](hid_t mt, void* buf) { return H5Dread(d->d.get(), mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); }, where);
  return v.result ? 0 : -1;
}
}  // namespace

Result<void> checkHdf5Structure(const std::string& path) {
  if (!hasHdf5Signature(path)) return {};
  auto f = H5File::open(path);  // through the checked driver
  if (!f) return f.error();
  // Every object reachable from the root, with its attributes' headers: the
  // group B-trees, symbol tables and object headers another HDF5 reader walks.
  const hid_t root = static_cast<hid_t>(f->id_);
  const herr_t r = H5Ovisit2(
      root, H5_INDEX_NAME, H5_ITER_NATIVE, [](hid_t, const char*, const H5O_info_t*, void*) -> herr_t { return 0; },
      nullptr, H5O_INFO_ALL);
  if (r < 0) return Error{path + ": a corrupt HDF5 file (" + hdf5Reason() + ")"};
  // Then the heap ID of every variable-length value of every attribute and
  // dataset, against the collections the file holds.
  auto heaps = f->heapsChecked();
  if (!heaps) return heaps.error();
  StructureVisit visit{heaps->get(), root, path, "/", {}};
  if (H5Ovisit2(root, H5_INDEX_NAME, H5_ITER_NATIVE, checkObjectHeapIds, &visit, H5O_INFO_BASIC) < 0) {
    if (visit.result) return Error{path + ": a corrupt HDF5 file (" + hdf5Reason() + ")"};
    return visit.result.error();
  }
  return {};
}

namespace {

// Reads a string from an open dataset or attribute of string type `t` and
// dataspace `sp` through `reader` (H5Dread or H5Aread). A variable-length
// value is read only after `heaps_checked` has checked the file's global heap
// collections (once per file) and its heap ID has been found in them
// (checkHeapIds).
constexpr hssize_t kMaxStringElements = 4096;
constexpr std::size_t kMaxStringBytes = std::size_t{16} << 20;

template <typename ReadFn, typename CheckFn>
Result<std::string> readStringValue(hid_t t, hid_t sp, ReadFn reader, CheckFn heaps_checked, const std::string& where) {
  if (H5Tget_class(t) != H5T_STRING) return Error{where + " is not a string"};
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  if (n < 1) return Error{where + " is empty"};
  if (n > kMaxStringElements)
    return Error{where + " holds " + std::to_string(n) + " strings (magvis reads string scalars, at most " +
                 std::to_string(kMaxStringElements) + ")"};
  if (H5Tis_variable_str(t) > 0) {
    auto heaps = heaps_checked();
    if (!heaps) return heaps.error();
    if (auto r = checkHeapIds(**heaps, static_cast<std::size_t>(n), 1, reader, where); !r) return r.error();
    std::vector<char*> buf(static_cast<std::size_t>(n), nullptr);
    Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.get(), H5T_VARIABLE);
    H5Tset_cset(mt.get(), H5Tget_cset(t));
    if (reader(mt.get(), buf.data()) < 0) return Error{where + ": read failed"};
    std::string out = buf[0] ? buf[0] : "";
    H5Dvlen_reclaim(mt.get(), sp, H5P_DEFAULT, buf.data());
    return out;
  }
  const std::size_t len = H5Tget_size(t);
  if (static_cast<double>(len) * static_cast<double>(n) > static_cast<double>(kMaxStringBytes))
    return Error{where + " declares " + std::to_string(n) + " strings of " + std::to_string(len) +
                 " bytes (at most 16 MiB in all)"};
  std::vector<char> buf(len * static_cast<std::size_t>(n) + 1, '\0');
  Handle mt(H5Tcopy(t), H5Tclose);
  if (reader(mt.get(), buf.data()) < 0) return Error{where + ": read failed"};
  std::string out(buf.data(), std::min(len, std::strlen(buf.data())));
  return out;
}

}  // namespace

Result<std::shared_ptr<const detail::GlobalHeapObjects>> H5File::heapsChecked() const {
  if (!heaps_) {
    auto r = walkGlobalHeaps(path_);
    if (!r) return r.error();
    heaps_ = std::make_shared<const detail::GlobalHeapObjects>(std::move(*r));
  }
  return heaps_;
}

Result<std::string> H5File::readString(const std::string& dataset) const {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  auto o = openDataset(static_cast<hid_t>(id_), has(dataset), dataset, where);
  if (!o) return o.error();
  return readStringValue(
      o->t.get(), o->s.get(),
      [&](hid_t mt, void* buf) { return H5Dread(o->d.get(), mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); },
      [&] { return heapsChecked(); }, where);
}

namespace {
// Opens attribute `name` of `object` (an id ≥ 0), or explains why it cannot.
// The object's attribute messages are checked first (checkHeaderAttributes):
// finding an attribute by name decodes them.
Result<std::int64_t> openAttribute(std::int64_t file, const std::string& path, const std::string& object,
                                   const std::string& name, bool object_exists, const std::string& where) {
  if (object != "/" && !object_exists) return Error{path + ": '" + object + "' not found"};
  if (auto r = checkHeaderAttributes(path, static_cast<hid_t>(file), object); !r) return r.error();
  if (H5Aexists_by_name(static_cast<hid_t>(file), object.c_str(), name.c_str(), H5P_DEFAULT) <= 0)
    return Error{where + " not found"};
  const hid_t a = H5Aopen_by_name(static_cast<hid_t>(file), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) return Error{where + " cannot be opened"};
  return static_cast<std::int64_t>(a);
}
}  // namespace

Result<bool> H5File::hasAttribute(const std::string& object, const std::string& name) const {
  if (object != "/" && !has(object)) return false;
  if (auto r = checkHeaderAttributes(path_, static_cast<hid_t>(id_), object); !r) return r.error();
  return H5Aexists_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

Result<std::string> H5File::readStringAttribute(const std::string& object, const std::string& name) const {
  const std::string where = path_ + ": attribute '" + name + "' of '" + object + "'";
  auto id = openAttribute(id_, path_, object, name, object == "/" || has(object), where);
  if (!id) return id.error();
  Handle a(static_cast<hid_t>(*id), H5Aclose);
  Handle t(H5Aget_type(a.get()), H5Tclose);
  Handle sp(H5Aget_space(a.get()), H5Sclose);
  return readStringValue(
      t.get(), sp.get(), [&](hid_t mt, void* buf) { return H5Aread(a.get(), mt, buf); }, [&] { return heapsChecked(); },
      where);
}

Result<void> H5File::writeString(const std::string& dataset, const std::string& value) {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  if (!createParents(static_cast<hid_t>(id_), dataset)) return Error{where + ": cannot create its groups"};
  Handle dcpl(untimedDatasetPlist(), H5Pclose);
  Handle d(H5Dcreate2(static_cast<hid_t>(id_), dataset.c_str(), t.get(), sp.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
           H5Dclose);
  if (!d.valid()) return Error{where + " cannot be created"};
  const char* p = value.c_str();
  if (H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) < 0) return Error{where + ": write failed"};
  return {};
}

Result<void> H5File::writeStringAttribute(const std::string& object, const std::string& name,
                                          const std::string& value) {
  const std::string where = path_ + ": attribute '" + name + "' of '" + object + "'";
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), t.get(), sp.get(), H5P_DEFAULT,
                             H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid()) return Error{where + " cannot be created"};
  const char* p = value.c_str();
  if (H5Awrite(a.get(), t.get(), &p) < 0) return Error{where + ": write failed"};
  return {};
}

namespace {
// Creates `dataset` (intermediate groups too) of the given shape and file type
// and writes `data` (mem_type, row-major); `compress`: chunked and deflated.
Result<void> createAndWrite(hid_t file, const std::string& where, const std::string& dataset,
                            const std::vector<std::size_t>& shape, std::size_t count, hid_t file_type, hid_t mem_type,
                            const void* data, bool compress) {
  std::size_t expect = 1;
  for (std::size_t n : shape) expect *= n;
  if (expect != count) return Error{where + ": " + std::to_string(count) + " values do not fill the shape"};
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  Handle s(
      shape.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
      H5Sclose);
  if (!createParents(file, dataset)) return Error{where + ": cannot create its groups"};
  Handle dcpl(untimedDatasetPlist(), H5Pclose);
  if (compress && count > 4096 && !dims.empty() && dims[0] > 0) {
    std::vector<hsize_t> chunk(dims);
    chunk[0] = std::min<hsize_t>(dims[0], std::max<hsize_t>(1, 65536 / std::max<hsize_t>(1, count / dims[0])));
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(dcpl.get(), 4);
  }
  Handle d(H5Dcreate2(file, dataset.c_str(), file_type, s.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return Error{where + " cannot be created"};
  if (count > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    return Error{where + ": write failed"};
  return {};
}
}  // namespace

Result<void> H5File::write(const std::string& dataset, const H5Array& a) {
  return createAndWrite(static_cast<hid_t>(id_), path_ + ": dataset '" + dataset + "'", dataset, a.dims, a.data.size(),
                        H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, a.data.data(), false);
}

Result<void> H5File::write(const std::string& dataset, const std::vector<std::size_t>& dims, const double* data) {
  std::size_t count = 1;
  for (std::size_t n : dims) count *= n;
  return createAndWrite(static_cast<hid_t>(id_), path_ + ": dataset '" + dataset + "'", dataset, dims, count,
                        H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data, false);
}

Result<void> H5File::writeBytes(const std::string& dataset, const H5Bytes& a) {
  return createAndWrite(static_cast<hid_t>(id_), path_ + ": dataset '" + dataset + "'", dataset, a.dims, a.data.size(),
                        H5T_STD_U8LE, H5T_NATIVE_UINT8, a.data.data(), true);
}

Result<H5Bytes> H5File::readBytes(const std::string& dataset) const {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  auto o = openDataset(static_cast<hid_t>(id_), has(dataset), dataset, where);
  if (!o) return o.error();
  if (H5Tget_class(o->t.get()) != H5T_INTEGER || H5Tget_size(o->t.get()) != 1 ||
      H5Tget_sign(o->t.get()) != H5T_SGN_NONE)
    return Error{where + " is not an 8-bit unsigned integer dataset"};
  auto count = declaredCount(static_cast<hid_t>(id_), o->dims, where);
  if (!count) return count.error();
  H5Bytes a;
  for (hsize_t k : o->dims) a.dims.push_back(static_cast<std::size_t>(k));
  const std::size_t n = *count;
  a.data.resize(n);
  if (n > 0 && H5Dread(o->d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data()) < 0)
    return Error{where + ": read failed"};
  return a;
}

Result<void> H5File::writeScalarAttribute(const std::string& object, const std::string& name, double value) {
  const std::string where = path_ + ": attribute '" + name + "' of '" + object + "'";
  if (object != "/" && !has(object)) return Error{path_ + ": '" + object + "' not found"};
  if (H5Aexists_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), H5P_DEFAULT) > 0) {
    return Error{where + " already exists"};
  }
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), H5T_IEEE_F64LE, sp.get(),
                             H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid()) return Error{where + " cannot be created"};
  if (H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value) < 0) return Error{where + ": write failed"};
  return {};
}

Result<double> H5File::readScalarAttribute(const std::string& object, const std::string& name) const {
  const std::string where = path_ + ": attribute '" + name + "' of '" + object + "'";
  auto id = openAttribute(id_, path_, object, name, object == "/" || has(object), where);
  if (!id) return id.error();
  Handle a(static_cast<hid_t>(*id), H5Aclose);
  Handle t(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(t.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) return Error{where + " is not numeric"};
  if (H5Tget_size(t.get()) > kMaxElementBytes)
    return Error{where + " declares a number of " + std::to_string(H5Tget_size(t.get())) + " bytes"};
  Handle sp(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  if (n != 1) return Error{where + " has " + std::to_string(n) + " elements, expected a scalar"};
  double value = 0.0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &value) < 0) return Error{where + ": read failed"};
  return value;
}

Result<std::vector<std::string>> H5File::list(const std::string& group) const {
  const std::string g = group.empty() ? std::string("/") : group;
  const std::string where = path_ + ": group '" + g + "'";
  if (!has(g)) return Error{where + " not found"};
  Handle grp(H5Gopen2(static_cast<hid_t>(id_), g.c_str(), H5P_DEFAULT), H5Gclose);
  if (!grp.valid()) return Error{where + " is not a group"};
  H5G_info_t ginfo;
  if (H5Gget_info(grp.get(), &ginfo) < 0) return Error{where + ": cannot count its links"};
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(ginfo.nlinks));
  for (hsize_t i = 0; i < ginfo.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(grp.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) return Error{where + ": cannot read the name of link " + std::to_string(i)};
    std::vector<char> buf(static_cast<std::size_t>(len) + 1, '\0');  // with the terminating NUL
    if (H5Lget_name_by_idx(grp.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, buf.data(), buf.size(), H5P_DEFAULT) < 0) {
      return Error{where + ": cannot read the name of link " + std::to_string(i)};
    }
    names.emplace_back(buf.data(), static_cast<std::size_t>(len));
  }
  std::sort(names.begin(), names.end());
  return names;
}

// ---------------------------------------------------------------------------
// H5RowWriter

Result<H5RowWriter> H5RowWriter::create(H5File& file, const std::string& name, std::size_t columns,
                                        const std::vector<std::string>& column_names, std::size_t chunk_rows) {
  return make(file, name, columns, column_names, chunk_rows, 2);
}

Result<H5RowWriter> H5RowWriter::createColumn(H5File& file, const std::string& name, std::size_t chunk_rows) {
  return make(file, name, 1, {}, chunk_rows, 1);
}

Result<H5RowWriter> H5RowWriter::make(H5File& file, const std::string& name, std::size_t columns,
                                      const std::vector<std::string>& column_names, std::size_t chunk_rows, int rank) {
  const std::string where = file.path_ + ": dataset '" + name + "'";
  if (file.id_ < 0) return Error{where + ": the file is not open"};
  if (columns == 0) return Error{where + ": a row writer needs at least one column"};
  if (chunk_rows == 0) return Error{where + ": chunk_rows must be at least 1"};
  // HDF5 limits a chunk to 4 GiB - 1 bytes.
  constexpr std::size_t kMaxChunkBytes = (std::size_t{1} << 32) - 1;
  if (columns > kMaxChunkBytes / sizeof(double) / chunk_rows) {
    return Error{where + ": a chunk of " + std::to_string(chunk_rows) + " rows x " + std::to_string(columns) +
                 " columns exceeds HDF5's 4 GiB chunk limit"};
  }
  std::string joined;
  if (!column_names.empty()) {
    if (column_names.size() != columns) {
      return Error{where + ": " + std::to_string(column_names.size()) + " column names for " + std::to_string(columns) +
                   " columns"};
    }
    for (std::size_t k = 0; k < columns; ++k) {
      const std::string& c = column_names[k];
      if (c.empty() || c.find(',') != std::string::npos) {
        return Error{where + ": column " + std::to_string(k) + " name '" + c + "' is empty or contains a comma"};
      }
      if (k > 0) joined += ',';
      joined += c;
    }
  }
  if (file.has(name)) return Error{where + " already exists"};

  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  const hsize_t dims[2] = {0, static_cast<hsize_t>(columns)};
  const hsize_t max_dims[2] = {H5S_UNLIMITED, static_cast<hsize_t>(columns)};
  Handle sp(H5Screate_simple(rank, dims, max_dims), H5Sclose);
  if (!createParents(static_cast<hid_t>(file.id_), name)) return Error{where + ": cannot create its groups"};
  Handle dcpl(untimedDatasetPlist(), H5Pclose);
  const hsize_t chunk[2] = {static_cast<hsize_t>(chunk_rows), static_cast<hsize_t>(columns)};
  if (!sp.valid() || !dcpl.valid() || H5Pset_chunk(dcpl.get(), rank, chunk) < 0) {
    return Error{where + ": cannot set up a chunked dataset"};
  }
  const hid_t d = H5Dcreate2(static_cast<hid_t>(file.id_), name.c_str(), H5T_IEEE_F64LE, sp.get(), lcpl.get(),
                             dcpl.get(), H5P_DEFAULT);
  if (d < 0) return Error{where + " cannot be created"};
  H5RowWriter w(where, name, d, columns, chunk_rows);  // owns d from here
  w.rank_ = rank;
  if (!column_names.empty()) {
    auto r = file.writeStringAttribute(name, "columns", joined);
    if (!r) return r.error();
  }
  return w;
}

H5RowWriter::H5RowWriter(std::string where, std::string name, std::int64_t id, std::size_t columns,
                         std::size_t chunk_rows)
    : where_(std::move(where)),
      name_(std::move(name)),
      id_(id),
      columns_(columns),
      chunk_rows_(chunk_rows),
      buffer_(columns * chunk_rows) {}

H5RowWriter::H5RowWriter(H5RowWriter&& o) noexcept
    : where_(std::move(o.where_)),
      name_(std::move(o.name_)),
      id_(std::exchange(o.id_, -1)),
      columns_(o.columns_),
      chunk_rows_(o.chunk_rows_),
      buffer_(std::move(o.buffer_)),
      buffered_(std::exchange(o.buffered_, 0)),
      rows_(std::exchange(o.rows_, 0)),
      rank_(o.rank_) {}

H5RowWriter& H5RowWriter::operator=(H5RowWriter&& o) noexcept {
  if (this != &o) {
    close();
    where_ = std::move(o.where_);
    name_ = std::move(o.name_);
    id_ = std::exchange(o.id_, -1);
    columns_ = o.columns_;
    chunk_rows_ = o.chunk_rows_;
    buffer_ = std::move(o.buffer_);
    buffered_ = std::exchange(o.buffered_, 0);
    rows_ = std::exchange(o.rows_, 0);
    rank_ = o.rank_;
  }
  return *this;
}

H5RowWriter::~H5RowWriter() { close(); }

void H5RowWriter::close() noexcept {
  if (id_ < 0) return;
  try {
    (void)flush();
  } catch (...) {  // std::bad_alloc while composing an error message
  }
  H5Dclose(static_cast<hid_t>(id_));
  id_ = -1;
}

Result<void> H5RowWriter::append(const double* row) {
  if (id_ < 0) return Error{"H5RowWriter: append to a closed (moved-from) writer"};
  if (buffered_ == chunk_rows_) {
    auto r = flush();
    if (!r) return r;
  }
  std::copy(row, row + columns_, buffer_.begin() + static_cast<std::ptrdiff_t>(buffered_ * columns_));
  ++buffered_;
  ++rows_;
  return {};
}

Result<void> H5RowWriter::append(const std::vector<double>& row) {
  if (row.size() != columns_) {
    return Error{where_ + ": row " + std::to_string(rows_) + " has " + std::to_string(row.size()) +
                 " values, expected " + std::to_string(columns_)};
  }
  return append(row.data());
}

Result<void> H5RowWriter::flush() {
  if (id_ < 0) return Error{"H5RowWriter: flush of a closed (moved-from) writer"};
  if (buffered_ == 0) return {};
  const hid_t d = static_cast<hid_t>(id_);
  const std::size_t first = rows_ - buffered_;  // rows already in the dataset
  const hsize_t extent[2] = {static_cast<hsize_t>(rows_), static_cast<hsize_t>(columns_)};
  if (H5Dset_extent(d, extent) < 0) {
    return Error{where_ + ": cannot extend to " + std::to_string(rows_) + " rows"};
  }
  Handle file_space(H5Dget_space(d), H5Sclose);
  const hsize_t start[2] = {static_cast<hsize_t>(first), 0};
  const hsize_t count[2] = {static_cast<hsize_t>(buffered_), static_cast<hsize_t>(columns_)};
  Handle mem_space(H5Screate_simple(rank_, count, nullptr), H5Sclose);
  if (!file_space.valid() || !mem_space.valid() ||
      H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0 ||
      H5Dwrite(d, H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, buffer_.data()) < 0) {
    return Error{where_ + ": writing rows " + std::to_string(first) + " to " + std::to_string(rows_ - 1) + " failed"};
  }
  buffered_ = 0;
  return {};
}

Result<H5RowReader> H5RowReader::open(const H5File& file, const std::string& name) {
  const std::string where = file.path_ + ": dataset '" + name + "'";
  if (file.id_ < 0) return Error{where + ": the file is not open"};
  auto o = openDataset(static_cast<hid_t>(file.id_), file.has(name), name, where);
  if (!o) return o.error();
  const H5T_class_t cls = H5Tget_class(o->t.get());
  const std::size_t rank = o->dims.size();
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || rank < 1 || rank > 2)
    return Error{where + " is not a numeric table (1-D or 2-D)"};
  const hsize_t dims[2] = {o->dims[0], rank == 2 ? o->dims[1] : 1};
  if (auto n = declaredCount(static_cast<hid_t>(file.id_), {dims[0], dims[1]}, where); !n) return n.error();
  const hid_t d = o->d.release();
  return H5RowReader(where, d, static_cast<std::size_t>(dims[0]), rank == 2 ? static_cast<std::size_t>(dims[1]) : 1,
                     static_cast<std::size_t>(rank));
}

H5RowReader::H5RowReader(H5RowReader&& o) noexcept
    : where_(std::move(o.where_)),
      id_(std::exchange(o.id_, -1)),
      rows_(o.rows_),
      columns_(o.columns_),
      rank_(o.rank_) {}

H5RowReader& H5RowReader::operator=(H5RowReader&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) H5Dclose(static_cast<hid_t>(id_));
    where_ = std::move(o.where_);
    id_ = std::exchange(o.id_, -1);
    rows_ = o.rows_;
    columns_ = o.columns_;
    rank_ = o.rank_;
  }
  return *this;
}

H5RowReader::~H5RowReader() {
  if (id_ >= 0) H5Dclose(static_cast<hid_t>(id_));
}

Result<void> H5RowReader::read(std::size_t first, std::size_t count, std::vector<double>& out) const {
  if (first > rows_ || count > rows_ - first)
    return Error{where_ + ": rows " + std::to_string(first) + " to " + std::to_string(first + count) + " of " +
                 std::to_string(rows_)};
  out.resize(count * columns_);
  if (count == 0) return {};
  Handle file_space(H5Dget_space(static_cast<hid_t>(id_)), H5Sclose);
  const hsize_t start[2] = {first, 0};
  const hsize_t n[2] = {count, columns_};
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, n, nullptr) < 0)
    return Error{where_ + ": cannot select rows " + std::to_string(first) + " to " + std::to_string(first + count)};
  Handle mem_space(H5Screate_simple(static_cast<int>(rank_), n, nullptr), H5Sclose);
  if (H5Dread(static_cast<hid_t>(id_), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, out.data()) <
      0)
    return Error{where_ + ": read of rows " + std::to_string(first) + " to " + std::to_string(first + count) +
                 " failed"};
  return {};
}

// ---- H5ImageWriter / H5ImageReader --------------------------------------------

namespace {
// The block (r0, c0, rows, cols) of a 2-D dataset selected in its file space,
// and its memory space; ok false when HDF5 refuses.
struct Block {
  Handle file_space, mem_space;
  bool ok = false;
};

Block selectBlock(hid_t d, std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols) {
  const hsize_t start[2] = {r0, c0};
  const hsize_t n[2] = {rows, cols};
  Block b{Handle(H5Dget_space(d), H5Sclose), Handle(H5Screate_simple(2, n, nullptr), H5Sclose)};
  b.ok = b.file_space.valid() && b.mem_space.valid() &&
         H5Sselect_hyperslab(b.file_space.get(), H5S_SELECT_SET, start, nullptr, n, nullptr) >= 0;
  return b;
}

std::string blockText(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols) {
  return "rows " + std::to_string(r0) + ".." + std::to_string(r0 + rows) + ", columns " + std::to_string(c0) + ".." +
         std::to_string(c0 + cols);
}
}  // namespace

H5ImageDataset::H5ImageDataset(H5ImageDataset&& o) noexcept
    : where_(std::move(o.where_)), id_(std::exchange(o.id_, -1)), rows_(o.rows_), cols_(o.cols_) {}

H5ImageDataset& H5ImageDataset::operator=(H5ImageDataset&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) H5Dclose(static_cast<hid_t>(id_));
    where_ = std::move(o.where_);
    id_ = std::exchange(o.id_, -1);
    rows_ = o.rows_;
    cols_ = o.cols_;
  }
  return *this;
}

H5ImageDataset::~H5ImageDataset() {
  if (id_ >= 0) H5Dclose(static_cast<hid_t>(id_));
}

Result<void> H5ImageDataset::checkBlock(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols) const {
  if (id_ < 0) return Error{"H5Image: a closed (moved-from) dataset"};
  if (r0 > rows_ || rows > rows_ - r0 || c0 > cols_ || cols > cols_ - c0)
    return Error{where_ + ": " + blockText(r0, c0, rows, cols) + " outside its " + std::to_string(rows_) + " x " +
                 std::to_string(cols_) + " pixels"};
  return {};
}

Result<H5ImageWriter> H5ImageWriter::create(H5File& file, const std::string& name, std::size_t rows, std::size_t cols,
                                            std::size_t chunk_px) {
  const std::string where = file.path_ + ": dataset '" + name + "'";
  if (file.id_ < 0) return Error{where + ": the file is not open"};
  if (rows == 0 || cols == 0 || chunk_px == 0)
    return Error{where + ": an image of " + std::to_string(rows) + " x " + std::to_string(cols) +
                 " pixels in tiles of " + std::to_string(chunk_px)};
  if (file.has(name)) return Error{where + " already exists"};
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  const hsize_t dims[2] = {rows, cols};
  Handle sp(H5Screate_simple(2, dims, nullptr), H5Sclose);
  if (!createParents(static_cast<hid_t>(file.id_), name)) return Error{where + ": cannot create its groups"};
  Handle dcpl(untimedDatasetPlist(), H5Pclose);
  const hsize_t chunk[2] = {std::min<hsize_t>(rows, chunk_px), std::min<hsize_t>(cols, chunk_px)};
  if (!sp.valid() || !dcpl.valid() || H5Pset_chunk(dcpl.get(), 2, chunk) < 0 || H5Pset_deflate(dcpl.get(), 4) < 0)
    return Error{where + ": cannot set up a chunked dataset"};
  const hid_t d = H5Dcreate2(static_cast<hid_t>(file.id_), name.c_str(), H5T_STD_U8LE, sp.get(), lcpl.get(), dcpl.get(),
                             H5P_DEFAULT);
  if (d < 0) return Error{where + " cannot be created"};
  return H5ImageWriter(where, d, rows, cols);
}

Result<void> H5ImageWriter::write(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols,
                                  const std::uint8_t* px) {
  if (auto e = checkBlock(r0, c0, rows, cols); !e) return e;
  if (rows == 0 || cols == 0) return {};
  const Block b = selectBlock(static_cast<hid_t>(id_), r0, c0, rows, cols);
  if (!b.ok ||
      H5Dwrite(static_cast<hid_t>(id_), H5T_NATIVE_UINT8, b.mem_space.get(), b.file_space.get(), H5P_DEFAULT, px) < 0)
    return Error{where_ + ": writing " + blockText(r0, c0, rows, cols) + " failed"};
  return {};
}

Result<H5ImageReader> H5ImageReader::open(const H5File& file, const std::string& name, std::size_t cache_bytes) {
  const std::string where = file.path_ + ": dataset '" + name + "'";
  if (file.id_ < 0) return Error{where + ": the file is not open"};
  auto o = openDataset(static_cast<hid_t>(file.id_), file.has(name), name, where);
  if (!o) return o.error();
  if (H5Tget_class(o->t.get()) != H5T_INTEGER || H5Tget_size(o->t.get()) != 1 ||
      H5Tget_sign(o->t.get()) != H5T_SGN_NONE || o->dims.size() != 2)
    return Error{where + " is not a 2-D 8-bit unsigned image"};
  if (auto n = declaredCount(static_cast<hid_t>(file.id_), o->dims, where); !n) return n.error();
  // Reopened with a chunk cache that holds the tiles a window of a few
  // frames covers (HDF5's default is 1 MiB).
  Handle dapl(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
  if (dapl.valid()) H5Pset_chunk_cache(dapl.get(), 12421, cache_bytes, 0.75);
  const hid_t d = H5Dopen2(static_cast<hid_t>(file.id_), name.c_str(), dapl.valid() ? dapl.get() : H5P_DEFAULT);
  if (d < 0) return Error{where + " cannot be opened"};
  return H5ImageReader(where, d, static_cast<std::size_t>(o->dims[0]), static_cast<std::size_t>(o->dims[1]));
}

Result<void> H5ImageReader::read(std::size_t r0, std::size_t c0, std::size_t rows, std::size_t cols,
                                 std::uint8_t* px) const {
  if (auto e = checkBlock(r0, c0, rows, cols); !e) return e;
  if (rows == 0 || cols == 0) return {};
  const Block b = selectBlock(static_cast<hid_t>(id_), r0, c0, rows, cols);
  if (!b.ok ||
      H5Dread(static_cast<hid_t>(id_), H5T_NATIVE_UINT8, b.mem_space.get(), b.file_space.get(), H5P_DEFAULT, px) < 0)
    return Error{where_ + ": reading " + blockText(r0, c0, rows, cols) + " failed"};
  return {};
}

}  // namespace magvis::io
