#include "magvis/io/h5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <numeric>

#include "magvis/core/assert.hpp"
#include <utility>

namespace magvis::io {

namespace {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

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

Result<H5File> H5File::open(const std::string& path, Mode mode) {
  silenceHdf5();
  hid_t id = mode == Mode::kRead        ? H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)
             : mode == Mode::kReadWrite ? H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)
                                        : H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) {
    return Error{path + ": cannot " + (mode == Mode::kTruncate ? "create" : "open") + " HDF5 file"};
  }
  return H5File(path, id);
}

H5File::H5File(H5File&& o) noexcept : path_(std::move(o.path_)), id_(std::exchange(o.id_, -1)) {}

H5File& H5File::operator=(H5File&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) H5Fclose(static_cast<hid_t>(id_));
    path_ = std::move(o.path_);
    id_ = std::exchange(o.id_, -1);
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

Result<H5Array> H5File::read(const std::string& dataset) const {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  if (!has(dataset)) return Error{where + " not found"};
  Handle d(H5Dopen2(static_cast<hid_t>(id_), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return Error{where + " cannot be opened"};
  Handle t(H5Dget_type(d.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(t.get());
  // Booleans written by Julia's HDF5.jl are an enum over int8 (FALSE = 0,
  // TRUE = 1); they are read as their integer values.
  const bool is_enum = cls == H5T_ENUM;
  if (cls != H5T_FLOAT && cls != H5T_INTEGER && !is_enum) return Error{where + " is not numeric"};
  Handle s(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  if (rank < 0) return Error{where + ": cannot read its shape"};
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
  H5Array a;
  for (hsize_t n : dims) a.dims.push_back(static_cast<std::size_t>(n));
  a.data.resize(std::accumulate(a.dims.begin(), a.dims.end(), std::size_t{1},
                                [](std::size_t x, std::size_t y) { return x * y; }));
  if (a.data.empty()) return a;
  if (is_enum) {
    Handle base(H5Tget_super(t.get()), H5Tclose);
    if (H5Tget_class(base.get()) != H5T_INTEGER || H5Tget_size(base.get()) > 8) {
      return Error{where + " is an enum over a non-integer type"};
    }
    // Read the raw enum values (stored as the base integer type), then widen
    // them in place; the buffer is sized for the wider type as H5Tconvert needs.
    std::vector<long long> buf(a.data.size());
    Handle mem(H5Tcopy(t.get()), H5Tclose);
    if (H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0 ||
        H5Tconvert(base.get(), H5T_NATIVE_LLONG, a.data.size(), buf.data(), nullptr, H5P_DEFAULT) < 0) {
      return Error{where + ": read failed"};
    }
    for (std::size_t k = 0; k < buf.size(); ++k) a.data[k] = static_cast<double>(buf[k]);
    return a;
  }
  if (H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data()) < 0) {
    return Error{where + ": read failed"};
  }
  return a;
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

namespace {

// Reads a string from an open dataset or attribute of string type `t` and
// dataspace `sp` through `reader` (H5Dread or H5Aread).
template <typename ReadFn>
Result<std::string> readStringValue(hid_t t, hid_t sp, ReadFn reader, const std::string& where) {
  if (H5Tget_class(t) != H5T_STRING) return Error{where + " is not a string"};
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  if (n < 1) return Error{where + " is empty"};
  if (H5Tis_variable_str(t) > 0) {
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
  std::vector<char> buf(len * static_cast<std::size_t>(n) + 1, '\0');
  Handle mt(H5Tcopy(t), H5Tclose);
  if (reader(mt.get(), buf.data()) < 0) return Error{where + ": read failed"};
  std::string out(buf.data(), std::min(len, std::strlen(buf.data())));
  return out;
}

}  // namespace

Result<std::string> H5File::readString(const std::string& dataset) const {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  if (!has(dataset)) return Error{where + " not found"};
  Handle d(H5Dopen2(static_cast<hid_t>(id_), dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) return Error{where + " cannot be opened"};
  Handle t(H5Dget_type(d.get()), H5Tclose);
  Handle sp(H5Dget_space(d.get()), H5Sclose);
  return readStringValue(t.get(), sp.get(), [&](hid_t mt, void* buf) {
    return H5Dread(d.get(), mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  }, where);
}

Result<std::string> H5File::readStringAttribute(const std::string& object, const std::string& name) const {
  const std::string where = path_ + ": attribute '" + name + "' of '" + object + "'";
  if (object != "/" && !has(object)) return Error{path_ + ": '" + object + "' not found"};
  if (H5Aexists_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), H5P_DEFAULT) <= 0) {
    return Error{where + " not found"};
  }
  Handle a(H5Aopen_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid()) return Error{where + " cannot be opened"};
  Handle t(H5Aget_type(a.get()), H5Tclose);
  Handle sp(H5Aget_space(a.get()), H5Sclose);
  return readStringValue(t.get(), sp.get(), [&](hid_t mt, void* buf) { return H5Aread(a.get(), mt, buf); },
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
  Handle d(H5Dcreate2(static_cast<hid_t>(id_), dataset.c_str(), t.get(), sp.get(), lcpl.get(), H5P_DEFAULT,
                      H5P_DEFAULT),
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
  Handle a(H5Acreate_by_name(static_cast<hid_t>(id_), object.c_str(), name.c_str(), t.get(), sp.get(),
                             H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid()) return Error{where + " cannot be created"};
  const char* p = value.c_str();
  if (H5Awrite(a.get(), t.get(), &p) < 0) return Error{where + ": write failed"};
  return {};
}

Result<void> H5File::write(const std::string& dataset, const H5Array& a) {
  const std::string where = path_ + ": dataset '" + dataset + "'";
  std::size_t expect = 1;
  for (std::size_t n : a.dims) expect *= n;
  if (expect != a.data.size()) {
    return Error{where + ": " + std::to_string(a.data.size()) + " values do not fill the shape"};
  }
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  std::vector<hsize_t> dims(a.dims.begin(), a.dims.end());
  Handle s(a.dims.empty() ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
           H5Sclose);
  Handle d(H5Dcreate2(static_cast<hid_t>(id_), dataset.c_str(), H5T_IEEE_F64LE, s.get(), lcpl.get(),
                      H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose);
  if (!d.valid()) return Error{where + " cannot be created"};
  if (H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data()) < 0) {
    return Error{where + ": write failed"};
  }
  return {};
}

}  // namespace magvis::io
