#include "magvis/io/h5.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <new>
#include <optional>
#include <unistd.h>

// Counts operator new calls, to show H5RowWriter::append allocates nothing on
// the C++ heap (HDF5 itself allocates with malloc, only when a chunk is written).
#include "support/alloc_hook.hpp"

namespace magvis::io {

namespace {
// Closes an HDF5 identifier (files made with the C API for a test).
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
}  // namespace

class H5Test : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_h5_test_" + std::to_string(::getpid()) + ".h5"))
                          .string();
  void TearDown() override { std::remove(path_.c_str()); }
};

TEST_F(H5Test, WriteThenReadRoundTripsShapeAndValues) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    H5Array a{{2, 3, 4}, {}};
    for (int i = 0; i < 24; ++i) a.data.push_back(0.5 * i - 3.0);
    ASSERT_TRUE(f->write("grp/sub/cube", a).ok());
    ASSERT_TRUE(f->write("scalar", H5Array{{}, {42.25}}).ok());
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_TRUE(f->has("grp/sub/cube"));
  EXPECT_FALSE(f->has("grp/missing/cube"));
  auto a = f->read("grp/sub/cube");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->dims, (std::vector<std::size_t>{2, 3, 4}));
  EXPECT_DOUBLE_EQ(a->at({1, 2, 3}), 0.5 * 23 - 3.0);
  EXPECT_DOUBLE_EQ(a->at({0, 1, 2}), 0.5 * 6 - 3.0);
  auto s = f->readScalar("scalar");
  ASSERT_TRUE(s);
  EXPECT_DOUBLE_EQ(*s, 42.25);
}

// write/readInto from and to caller memory, shape without reading.
TEST_F(H5Test, CallerMemoryWriteReadIntoAndShape) {
  const std::vector<double> v = {1.5, -2.0, 3.25, 4.0, 5.0, 6.5};
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("g/grid", {2, 3}, v.data()));
    ASSERT_TRUE(f->write("ints", H5Array{{3}, {1, 2, 3}}));
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto shape = f->shape("g/grid");
  ASSERT_TRUE(shape) << shape.error().message;
  EXPECT_EQ(*shape, (std::vector<std::size_t>{2, 3}));
  std::vector<double> back(6, 0.0);
  ASSERT_TRUE(f->readInto("g/grid", back.data(), back.size()));
  EXPECT_EQ(back, v);
  auto wrong = f->readInto("g/grid", back.data(), 5);
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().message.find("dataset 'g/grid' has 6 values, expected 5"), std::string::npos)
      << wrong.error().message;
  EXPECT_FALSE(f->readInto("missing", back.data(), 6));
  EXPECT_FALSE(f->shape("missing"));
}

TEST_F(H5Test, StringsAndAttributesRoundTrip) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("m/map", H5Array{{2, 2}, {1, 2, 3, 4}}).ok());
    ASSERT_TRUE(f->writeString("m/info", "Kansas survey, 305 m — µT").ok());
    ASSERT_TRUE(f->writeStringAttribute("m/map", "layout", "row-major ny x nx").ok());
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto info = f->readString("m/info");
  ASSERT_TRUE(info) << info.error().message;
  EXPECT_EQ(*info, "Kansas survey, 305 m — µT");
  auto layout = f->readStringAttribute("m/map", "layout");
  ASSERT_TRUE(layout) << layout.error().message;
  EXPECT_EQ(*layout, "row-major ny x nx");
  auto none = f->readStringAttribute("m/map", "units");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("'units'"), std::string::npos);
  EXPECT_FALSE(f->readString("m/map"));  // numeric, not a string
}

// HDF5.jl stores Bool arrays as an enum {FALSE = 0, TRUE = 1} over int8.
TEST_F(H5Test, JuliaBoolEnumReadsAsZeroOne) {
  {
    hid_t f = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t e = H5Tenum_create(H5T_NATIVE_INT8);
    signed char v0 = 0, v1 = 1;
    H5Tenum_insert(e, "FALSE", &v0);
    H5Tenum_insert(e, "TRUE", &v1);
    hsize_t dims[2] = {2, 3};
    hid_t sp = H5Screate_simple(2, dims, nullptr);
    hid_t d = H5Dcreate2(f, "mask", e, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const signed char data[6] = {1, 0, 1, 1, 1, 0};
    H5Dwrite(d, e, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(d);
    H5Sclose(sp);
    H5Tclose(e);
    H5Fclose(f);
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto m = f->read("mask");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(m->data, (std::vector<double>{1, 0, 1, 1, 1, 0}));
}

TEST_F(H5Test, ErrorsNameFileAndDataset) {
  auto missing = H5File::open("/nonexistent/dir/flight.h5");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/dir/flight.h5"), std::string::npos);
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("v", H5Array{{3}, {1, 2, 3}}).ok());
    auto bad = f->write("w", H5Array{{4}, {1, 2}});
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("'w'"), std::string::npos);
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto r = f->read("lat");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(path_), std::string::npos);
  EXPECT_NE(r.error().message.find("'lat' not found"), std::string::npos);
  auto s = f->readScalar("v");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("3 elements"), std::string::npos);
}

// GIVEN a file that cannot be created or opened THEN the error says why, as
// the operating system or HDF5 told it (not only that it failed).
TEST_F(H5Test, CreateAndOpenErrorsSayWhy) {
  auto c = H5File::open("/nonexistent/dir/out.h5", H5File::Mode::kTruncate);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("/nonexistent/dir/out.h5: cannot create HDF5 file"), std::string::npos)
      << c.error().message;
  EXPECT_NE(c.error().message.find("No such file or directory"), std::string::npos) << c.error().message;
  auto o = H5File::open("/nonexistent/dir/in.h5");
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("No such file or directory"), std::string::npos) << o.error().message;
  {
    std::FILE* f = std::fopen(path_.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("tt,lat\n0,39\n", f);
    std::fclose(f);
  }
  auto text = H5File::open(path_);
  ASSERT_FALSE(text);
  EXPECT_NE(text.error().message.find(path_ + ": cannot open HDF5 file ("), std::string::npos) << text.error().message;
  EXPECT_EQ(text.error().message.find("No such file or directory"), std::string::npos) << text.error().message;
}

// Found by fuzz_map_h5: a dataspace of a few bytes declared 3 x 2^32 values
// (never written: HDF5's fill value) and read() allocated them (96 GiB,
// std::bad_alloc). A declared size beyond what the file can hold (1100
// values per byte of file: deflate's limit is 1032:1) is refused before
// allocating, naming the file, the dataset and the shape; so is a row reader
// over such a dataset.
TEST_F(H5Test, RefusesADatasetLargerThanTheFileCanHold) {
  {
    hid_t f = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dims[2] = {3, hsize_t{1} << 32}, chunk[2] = {1, 1024};
    hid_t sp = H5Screate_simple(2, dims, nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 2, chunk);
    hid_t d = H5Dcreate2(f, "xx", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(sp);
    H5Fclose(f);
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  auto a = f->read("xx");
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find(path_ + ": dataset 'xx' declares 3 x 4294967296 values, more than a file of "),
            std::string::npos)
      << a.error().message;
  auto r = H5RowReader::open(*f, "xx");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("declares 3 x 4294967296 values"), std::string::npos) << r.error().message;
}

// Found by fuzz_flight_h5: a global heap collection whose free-space object
// declares 0 bytes made HDF5 1.10 loop forever reading a variable-length
// string attribute. The collection is walked with bounds first.
TEST_F(H5Test, RefusesACorruptGlobalHeapInsteadOfLoopingInHdf5) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(f->write("x", H5Array{{2}, {1.0, 2.0}}));
    ASSERT_TRUE(f->writeStringAttribute("/", "format", "magvis-flight"));
  }
  {
    auto f = H5File::open(path_);
    ASSERT_TRUE(f);
    auto v = f->readStringAttribute("/", "format");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(*v, "magvis-flight");
  }
  std::string bytes;
  {
    std::ifstream in(path_, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t at = bytes.find("GCOL\x01");
  ASSERT_NE(at, std::string::npos);
  const auto u64 = [&](std::size_t p) {
    std::uint64_t v = 0;
    for (int k = 7; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(bytes[p + static_cast<std::size_t>(k)]);
    return v;
  };
  const std::uint64_t size = u64(at + 8);
  ASSERT_GE(size, 4096u);
  // Walk to the free-space object (index 0) and declare it empty.
  std::size_t p = 16, free_at = 0;
  while (p + 16 <= size) {
    const unsigned idx = static_cast<unsigned char>(bytes[at + p]) |
                         (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + p + 1])) << 8);
    if (idx == 0) {
      free_at = at + p;
      break;
    }
    p += 16 + ((u64(at + p + 8) + 7) / 8) * 8;
  }
  ASSERT_NE(free_at, 0u);
  for (int k = 0; k < 8; ++k) bytes[free_at + 8 + static_cast<std::size_t>(k)] = '\0';
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;

  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  auto v = f->readStringAttribute("/", "format");
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find(path_ + ": corrupt global heap collection at byte " + std::to_string(at) +
                                   " (object 0 at byte " + std::to_string(free_at) + " declares 0 bytes"),
            std::string::npos)
      << v.error().message;
  // Numbers are still read: only variable-length values live in the heap.
  auto x = f->read("x");
  ASSERT_TRUE(x) << x.error().message;
  EXPECT_EQ(x->data, (std::vector<double>{1.0, 2.0}));
  EXPECT_FALSE(checkHdf5GlobalHeaps(path_));
}

// Attribute messages are checked with bounds before HDF5 decodes them
// (HDF5 1.10.8 decodes a datatype, dataspace and values past the message's
// end: a heap overflow found by fuzz_map_h5). Headers of both versions with
// continuation chunks (40 attributes on one object) read as before; a message
// whose fields overrun it is refused, naming the object.
TEST_F(H5Test, AttributeMessagesAreCheckedBeforeHdf5DecodesThem) {
  for (const bool latest : {false, true}) {
    SCOPED_TRACE(latest ? "version 2 headers" : "version 1 headers");
    {
      Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
      if (latest) H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
      Handle file(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
      ASSERT_TRUE(file.valid());
      Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
      H5Pset_attr_phase_change(gcpl.get(), 1000, 900);  // compact: every attribute in the header
      H5Pset_attr_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED);
      Handle g(H5Gcreate2(file.get(), "grid", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
      Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
      for (int k = 0; k < 40; ++k) {
        const std::string name = "attribute_" + std::to_string(k);
        Handle a(H5Acreate2(g.get(), name.c_str(), H5T_IEEE_F64LE, sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
        const double v = 0.5 * k;
        ASSERT_GE(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &v), 0);
      }
    }
    ASSERT_TRUE(checkHdf5Structure(path_)) << checkHdf5Structure(path_).error().message;
    auto f = H5File::open(path_);
    ASSERT_TRUE(f) << f.error().message;
    for (int k : {0, 17, 39}) {
      auto v = f->readScalarAttribute("grid", "attribute_" + std::to_string(k));
      ASSERT_TRUE(v) << v.error().message;
      EXPECT_EQ(*v, 0.5 * k);
    }
    auto has = f->hasAttribute("grid", "attribute_39");
    ASSERT_TRUE(has) << has.error().message;
    EXPECT_TRUE(*has);
  }
  // A version 1 attribute message ("format" on the root) whose dataspace is
  // declared 65535 bytes long.
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(f->writeStringAttribute("/", "format", "magvis-flight"));
  }
  std::string bytes;
  {
    std::ifstream in(path_, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t name_at = bytes.find(std::string("format\0", 7));
  ASSERT_NE(name_at, std::string::npos);
  ASSERT_GE(name_at, 8u);
  const std::size_t m = name_at - 8;  // version 1, reserved, name size 7, datatype size, dataspace size
  ASSERT_EQ(bytes[m], '\x01');
  ASSERT_EQ(bytes[m + 2], '\x07');
  auto v = H5File::open(path_)->readStringAttribute("/", "format");
  ASSERT_TRUE(v) << v.error().message;
  bytes[m + 6] = '\xff';
  bytes[m + 7] = '\xff';
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  v = f->readStringAttribute("/", "format");
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find(path_ + ": a corrupt HDF5 file (object '/': an attribute message of "),
            std::string::npos)
      << v.error().message;
  EXPECT_NE(v.error().message.find("declares a name of 7, a datatype of "), std::string::npos) << v.error().message;
  EXPECT_NE(v.error().message.find(" and a dataspace of 65535 bytes"), std::string::npos) << v.error().message;
  EXPECT_FALSE(f->hasAttribute("/", "format"));
  EXPECT_FALSE(checkHdf5Structure(path_));
}

// A heap ID naming an object its collection does not hold, or declaring more
// characters than the object has: HDF5 1.10.8's H5HG_read dereferences the
// first (SEGV, found by fuzz_map_h5) and copies the second past its buffer.
TEST_F(H5Test, RefusesAHeapIdTheCollectionDoesNotHold) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(f->writeStringAttribute("/", "format", "magvis-flight"));
    ASSERT_TRUE(f->writeString("info", "a survey at 300 m"));
  }
  ASSERT_TRUE(checkHdf5Structure(path_)) << checkHdf5Structure(path_).error().message;
  std::string clean;
  {
    std::ifstream in(path_, std::ios::binary);
    clean.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t gcol = clean.find("GCOL\x01");
  ASSERT_NE(gcol, std::string::npos);
  // The stored value: 4-byte length, 8-byte collection address, 4-byte index.
  const auto storedId = [&](std::uint32_t length, std::uint32_t index) {
    std::string id;
    for (int k = 0; k < 4; ++k) id += static_cast<char>((length >> (8 * k)) & 0xff);
    for (int k = 0; k < 8; ++k) id += static_cast<char>((static_cast<std::uint64_t>(gcol) >> (8 * k)) & 0xff);
    for (int k = 0; k < 4; ++k) id += static_cast<char>((index >> (8 * k)) & 0xff);
    return id;
  };
  const auto patched = [&](const std::string& from, const std::string& to) {
    std::string bytes = clean;
    const std::size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos);
    EXPECT_EQ(bytes.find(from, at + 1), std::string::npos);
    if (at != std::string::npos) bytes.replace(at, from.size(), to);
    std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;
  };
  std::optional<std::uint32_t> format_index, info_index;
  for (std::uint32_t idx = 1; idx <= 2; ++idx) {
    if (clean.find(storedId(13, idx)) != std::string::npos) format_index = idx;
    if (clean.find(storedId(17, idx)) != std::string::npos) info_index = idx;
  }
  ASSERT_TRUE(format_index && info_index);

  patched(storedId(13, *format_index), storedId(13, 9));
  {
    auto f = H5File::open(path_);
    ASSERT_TRUE(f) << f.error().message;
    auto v = f->readStringAttribute("/", "format");
    ASSERT_FALSE(v);
    EXPECT_NE(v.error().message.find(path_ +
                                     ": attribute 'format' of '/' names global heap object 9 of a collection "
                                     "at byte " +
                                     std::to_string(gcol) + ", which the file does not hold"),
              std::string::npos)
        << v.error().message;
    auto info = f->readString("info");  // the other value is still read
    ASSERT_TRUE(info) << info.error().message;
    EXPECT_EQ(*info, "a survey at 300 m");
  }
  auto s = checkHdf5Structure(path_);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("attribute 'format' of '/' names global heap object 9"), std::string::npos)
      << s.error().message;

  patched(storedId(17, *info_index), storedId(4000, *info_index));
  {
    auto f = H5File::open(path_);
    ASSERT_TRUE(f) << f.error().message;
    auto v = f->readString("info");
    ASSERT_FALSE(v);
    EXPECT_NE(v.error().message.find(path_ + ": dataset 'info' declares 4000 elements of 1 bytes for a heap object "
                                             "of 17 bytes"),
              std::string::npos)
        << v.error().message;
  }
  s = checkHdf5Structure(path_);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("dataset '/info' declares 4000 elements"), std::string::npos) << s.error().message;
}

// Found by fuzz_flight_flat: a contiguous dataset whose layout declares less
// storage than its values need made HDF5 1.10 copy past its buffer (a
// segmentation fault in H5Dread). The layout is checked first.
TEST_F(H5Test, RefusesAStorageSizeThatIsNotTheValues) {
  haddr_t offset = HADDR_UNDEF;
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("x", H5Array{{4}, {1.0, 2.0, 3.0, 4.0}}));
  }
  {
    hid_t f = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = H5Dopen2(f, "x", H5P_DEFAULT);
    offset = H5Dget_offset(d);
    H5Dclose(d);
    H5Fclose(f);
  }
  ASSERT_NE(offset, HADDR_UNDEF);
  std::string bytes;
  {
    std::ifstream in(path_, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  // The layout message (version 3, contiguous): address, then size (32 bytes).
  std::string pattern = "\x03\x01";
  for (int k = 0; k < 8; ++k) pattern += static_cast<char>((offset >> (8 * k)) & 0xff);
  std::string size32(8, '\0');
  size32[0] = 32;
  const std::size_t at = bytes.find(pattern + size32);
  ASSERT_NE(at, std::string::npos);
  bytes[at + pattern.size()] = 16;
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  auto x = f->read("x");
  ASSERT_FALSE(x);
  EXPECT_NE(
      x.error().message.find(path_ + ": dataset 'x' is corrupt: its contiguous storage holds 16 bytes for 4 values "
                                     "of 8 bytes"),
      std::string::npos)
      << x.error().message;
  // Found by fuzz_flight_flat: a declared size of 2^64 - 1 bytes (the check
  // itself converted it through a double, out of range).
  { const H5File closing = std::move(*f); }  // HDF5 would reuse the open file's metadata
  for (int k = 0; k < 8; ++k) bytes[at + pattern.size() + static_cast<std::size_t>(k)] = '\xff';
  std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;
  auto g = H5File::open(path_);
  ASSERT_TRUE(g) << g.error().message;
  auto y = g->read("x");
  ASSERT_FALSE(y);
  EXPECT_NE(y.error().message.find("contiguous storage holds 18446744073709551615 bytes for 4 values"),
            std::string::npos)
      << y.error().message;
}

// Found by fuzz_flight_flat: a chunked dataset declaring chunks of gigabytes
// (HDF5 allocates a whole chunk to read it), and numbers of 64 bytes. Both
// are refused before HDF5 reads.
TEST_F(H5Test, RefusesHugeChunksAndHugeNumbers) {
  {
    hid_t f = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dims[1] = {10}, max[1] = {H5S_UNLIMITED}, chunk[1] = {hsize_t{1} << 26};
    hid_t sp = H5Screate_simple(1, dims, max);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    ASSERT_GE(H5Pset_chunk(dcpl, 1, chunk), 0);
    hid_t d = H5Dcreate2(f, "chunky", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(sp);
    hid_t wide = H5Tcopy(H5T_STD_I32LE);
    ASSERT_GE(H5Tset_size(wide, 64), 0);
    hid_t sp1 = H5Screate(H5S_SCALAR);
    hid_t d1 = H5Dcreate2(f, "wide", wide, sp1, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(d1, 0);
    H5Dclose(d1);
    H5Sclose(sp1);
    H5Tclose(wide);
    H5Fclose(f);
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  auto a = f->read("chunky");
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find(path_ + ": dataset 'chunky' is stored in chunks of 67108864 values of 8 bytes"),
            std::string::npos)
      << a.error().message;
  auto r = H5RowReader::open(*f, "chunky");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("chunks of 67108864 values"), std::string::npos) << r.error().message;
  auto w = f->read("wide");
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find(path_ + ": dataset 'wide' declares numbers of 64 bytes (at most 16)"),
            std::string::npos)
      << w.error().message;
}

using H5RowWriterTest = H5Test;

namespace {
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_F(H5RowWriterTest, AppendsTenThousandRowsInChunksAndReadsBackExactly) {
  constexpr std::size_t kRows = 10007, kCols = 5;
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    auto w = H5RowWriter::create(*f, "sim/truth", kCols, {"t", "x", "y", "z", "b"}, 1000);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(w->columns(), kCols);
    double row[kCols];
    const std::size_t news_before = magvis::test::g_allocations;
    for (std::size_t i = 0; i < kRows; ++i) {
      for (std::size_t c = 0; c < kCols; ++c) row[c] = static_cast<double>(i * 10 + c);
      auto r = w->append(row);
      ASSERT_TRUE(r) << r.error().message;
    }
    EXPECT_EQ(magvis::test::g_allocations, news_before) << "append allocated";
    EXPECT_EQ(w->rows(), kRows);
    auto r = w->flush();
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(w->rows(), kRows);
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  auto a = f->read("sim/truth");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->dims, (std::vector<std::size_t>{kRows, kCols}));
  ASSERT_EQ(a->size(), kRows * kCols);
  for (std::size_t i = 0; i < kRows; ++i) {
    for (std::size_t c = 0; c < kCols; ++c) {
      ASSERT_EQ(a->at({i, c}), static_cast<double>(i * 10 + c)) << "row " << i << " column " << c;
    }
  }
  auto cols = f->readStringAttribute("sim/truth", "columns");
  ASSERT_TRUE(cols) << cols.error().message;
  EXPECT_EQ(*cols, "t,x,y,z,b");
  // Chunked by 1000 rows, unlimited rows, fixed columns.
  hid_t fid = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(fid, "sim/truth", H5P_DEFAULT);
  hid_t dcpl = H5Dget_create_plist(d);
  hsize_t chunk[2] = {0, 0};
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
  EXPECT_EQ(H5Pget_chunk(dcpl, 2, chunk), 2);
  EXPECT_EQ(chunk[0], 1000u);
  EXPECT_EQ(chunk[1], kCols);
  hid_t sp = H5Dget_space(d);
  hsize_t dims[2], max_dims[2];
  H5Sget_simple_extent_dims(sp, dims, max_dims);
  EXPECT_EQ(max_dims[0], H5S_UNLIMITED);
  EXPECT_EQ(max_dims[1], kCols);
  H5Sclose(sp);
  H5Pclose(dcpl);
  H5Dclose(d);
  H5Fclose(fid);
}

TEST_F(H5RowWriterTest, ZeroRowsLeaveAnEmptyDataset) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    auto w = H5RowWriter::create(*f, "empty", 5);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_TRUE(w->flush().ok());
    EXPECT_EQ(w->rows(), 0u);
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  ASSERT_TRUE(f->has("empty"));
  auto a = f->read("empty");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->dims, (std::vector<std::size_t>{0, 5}));
  EXPECT_TRUE(a->data.empty());
  EXPECT_FALSE(f->readStringAttribute("empty", "columns"));  // no names given, no attribute
  auto s = f->readScalar("empty");
  ASSERT_FALSE(s);
  EXPECT_TRUE(contains(s.error().message, "0 elements")) << s.error().message;
}

TEST_F(H5RowWriterTest, WrongRowSizeIsAnErrorNamingDatasetAndSizes) {
  auto f = H5File::open(path_, H5File::Mode::kTruncate);
  ASSERT_TRUE(f);
  auto w = H5RowWriter::create(*f, "out/solution", 5, {}, 4);
  ASSERT_TRUE(w);
  ASSERT_TRUE(w->append(std::vector<double>{1, 2, 3, 4, 5}).ok());
  auto r = w->append(std::vector<double>{1, 2, 3});
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, path_)) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "'out/solution'")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "has 3 values, expected 5")) << r.error().message;
  EXPECT_EQ(w->rows(), 1u);  // the bad row was not appended
  ASSERT_TRUE(w->append(std::vector<double>{6, 7, 8, 9, 10}).ok());
  ASSERT_TRUE(w->flush().ok());
  auto a = f->read("out/solution");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->dims, (std::vector<std::size_t>{2, 5}));
  EXPECT_EQ(a->data, (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
}

TEST_F(H5RowWriterTest, CreateRefusesBadArguments) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("taken", H5Array{{1}, {1}}).ok());
    auto taken = H5RowWriter::create(*f, "taken", 2);
    ASSERT_FALSE(taken);
    EXPECT_TRUE(contains(taken.error().message, "'taken' already exists")) << taken.error().message;
    auto no_cols = H5RowWriter::create(*f, "a", 0);
    ASSERT_FALSE(no_cols);
    EXPECT_TRUE(contains(no_cols.error().message, "at least one column")) << no_cols.error().message;
    auto no_chunk = H5RowWriter::create(*f, "a", 2, {}, 0);
    ASSERT_FALSE(no_chunk);
    EXPECT_TRUE(contains(no_chunk.error().message, "chunk_rows")) << no_chunk.error().message;
    auto names = H5RowWriter::create(*f, "a", 3, {"x", "y"});
    ASSERT_FALSE(names);
    EXPECT_TRUE(contains(names.error().message, "2 column names for 3 columns")) << names.error().message;
    auto comma = H5RowWriter::create(*f, "a", 2, {"x", "y,z"});
    ASSERT_FALSE(comma);
    EXPECT_TRUE(contains(comma.error().message, "'y,z'")) << comma.error().message;
    EXPECT_FALSE(f->has("a"));  // nothing was created
  }
  auto ro = H5File::open(path_);
  ASSERT_TRUE(ro);
  auto w = H5RowWriter::create(*ro, "b", 2);
  ASSERT_FALSE(w);
  EXPECT_TRUE(contains(w.error().message, "'b' cannot be created")) << w.error().message;
}

TEST_F(H5RowWriterTest, InterleavedWritersAndMovedWriterAndFileKeepWorking) {
  constexpr std::size_t kRows = 50;
  {
    auto opened = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(opened);
    auto a = H5RowWriter::create(*opened, "run/a", 3, {"i", "2i", "3i"}, 7);
    auto b = H5RowWriter::create(*opened, "run/b", 2, {}, 5);
    ASSERT_TRUE(a) << a.error().message;
    ASSERT_TRUE(b) << b.error().message;
    H5File file = std::move(*opened);  // the writers hold their datasets, not the H5File
    H5RowWriter a1 = std::move(*a);
    std::optional<H5RowWriter> a2;  // a1 is moved into a2 mid-stream
    for (std::size_t i = 0; i < kRows; ++i) {
      const double x = static_cast<double>(i);
      if (i == 23) {
        a2.emplace(std::move(a1));
        auto dead = a1.append(std::vector<double>{0, 0, 0});  // NOLINT(bugprone-use-after-move)
        EXPECT_FALSE(dead.ok());
      }
      H5RowWriter& wa = a2 ? *a2 : a1;
      ASSERT_TRUE(wa.append(std::vector<double>{x, 2 * x, 3 * x}).ok());
      ASSERT_TRUE(b->append(std::vector<double>{-x, x + 0.5}).ok());
      ASSERT_TRUE(b->append(std::vector<double>{-x - 0.25, x + 0.75}).ok());
    }
    EXPECT_EQ(a2->rows(), kRows);
    EXPECT_EQ(b->rows(), 2 * kRows);
    ASSERT_TRUE(a2->flush().ok());
    // b is flushed by its destructor.
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto a = f->read("run/a");
  auto b = f->read("run/b");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(b) << b.error().message;
  ASSERT_EQ(a->dims, (std::vector<std::size_t>{kRows, 3}));
  ASSERT_EQ(b->dims, (std::vector<std::size_t>{2 * kRows, 2}));
  for (std::size_t i = 0; i < kRows; ++i) {
    const double x = static_cast<double>(i);
    EXPECT_EQ(a->at({i, 0}), x);
    EXPECT_EQ(a->at({i, 1}), 2 * x);
    EXPECT_EQ(a->at({i, 2}), 3 * x);
    EXPECT_EQ(b->at({2 * i, 0}), -x);
    EXPECT_EQ(b->at({2 * i, 1}), x + 0.5);
    EXPECT_EQ(b->at({2 * i + 1, 0}), -x - 0.25);
    EXPECT_EQ(b->at({2 * i + 1, 1}), x + 0.75);
  }
  auto names = f->readStringAttribute("run/a", "columns");
  ASSERT_TRUE(names);
  EXPECT_EQ(*names, "i,2i,3i");
}

// The writer's dataset keeps the file open inside HDF5 (weak close degree):
// closing the H5File first is safe and the rows still reach the file.
TEST_F(H5RowWriterTest, WriterOutlivingItsFileStillWrites) {
  std::optional<H5RowWriter> w;
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    auto created = H5RowWriter::create(*f, "late", 2, {}, 3);
    ASSERT_TRUE(created);
    w.emplace(std::move(*created));
    ASSERT_TRUE(w->append(std::vector<double>{1, 2}).ok());
  }  // H5File closed here
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(w->append(std::vector<double>{static_cast<double>(i), 0.5}).ok());
  }
  ASSERT_TRUE(w->flush().ok());
  // Still open inside HDF5: it cannot be truncated meanwhile.
  EXPECT_FALSE(H5File::open(path_, H5File::Mode::kTruncate));
  w.reset();
  auto f = H5File::open(path_);
  ASSERT_TRUE(f) << f.error().message;
  auto a = f->read("late");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->dims, (std::vector<std::size_t>{11, 2}));
  EXPECT_EQ(a->at({0, 0}), 1.0);
  EXPECT_EQ(a->at({0, 1}), 2.0);
  EXPECT_EQ(a->at({10, 0}), 9.0);
  EXPECT_EQ(a->at({10, 1}), 0.5);
}

TEST_F(H5RowWriterTest, ReadWriteModeAddsAStreamToAnExistingFile) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("flight/mag", H5Array{{3}, {1, 2, 3}}).ok());
  }
  {
    auto f = H5File::open(path_, H5File::Mode::kReadWrite);
    ASSERT_TRUE(f) << f.error().message;
    auto w = H5RowWriter::create(*f, "flight/solution", 2, {"lat", "lon"}, 2);
    ASSERT_TRUE(w);
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(w->append(std::vector<double>{i * 1.5, -i * 2.0}).ok());
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto mag = f->read("flight/mag");
  ASSERT_TRUE(mag);
  EXPECT_EQ(mag->data, (std::vector<double>{1, 2, 3}));
  auto sol = f->read("flight/solution");
  ASSERT_TRUE(sol) << sol.error().message;
  EXPECT_EQ(sol->dims, (std::vector<std::size_t>{5, 2}));
  EXPECT_EQ(sol->data, (std::vector<double>{0, 0, 1.5, -2, 3, -4, 4.5, -6, 6, -8}));
}

TEST_F(H5Test, ScalarAttributesRoundTrip) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("g/h/v", H5Array{{2}, {1, 2}}).ok());
    ASSERT_TRUE(f->writeScalarAttribute("g/h/v", "scale", 0.1).ok());
    ASSERT_TRUE(f->writeScalarAttribute("g", "altitude_m", -305.125).ok());
    ASSERT_TRUE(f->writeScalarAttribute("/", "version", 3.0).ok());
    ASSERT_TRUE(f->writeScalarAttribute("g/h/v", "tiny", 4.9406564584124654e-324).ok());
    ASSERT_TRUE(f->writeStringAttribute("g/h/v", "units", "nT").ok());
    auto again = f->writeScalarAttribute("g", "altitude_m", 1.0);
    ASSERT_FALSE(again.ok());
    EXPECT_TRUE(contains(again.error().message, "'altitude_m' of 'g' already exists")) << again.error().message;
    auto nowhere = f->writeScalarAttribute("g/missing", "x", 1.0);
    ASSERT_FALSE(nowhere.ok());
    EXPECT_TRUE(contains(nowhere.error().message, "'g/missing' not found")) << nowhere.error().message;
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto scale = f->readScalarAttribute("g/h/v", "scale");
  ASSERT_TRUE(scale) << scale.error().message;
  EXPECT_EQ(*scale, 0.1);
  auto alt = f->readScalarAttribute("g", "altitude_m");
  ASSERT_TRUE(alt) << alt.error().message;
  EXPECT_EQ(*alt, -305.125);
  auto version = f->readScalarAttribute("/", "version");
  ASSERT_TRUE(version) << version.error().message;
  EXPECT_EQ(*version, 3.0);
  auto tiny = f->readScalarAttribute("g/h/v", "tiny");
  ASSERT_TRUE(tiny) << tiny.error().message;
  EXPECT_EQ(*tiny, 4.9406564584124654e-324);
  auto text = f->readScalarAttribute("g/h/v", "units");
  ASSERT_FALSE(text);
  EXPECT_TRUE(contains(text.error().message, "not numeric")) << text.error().message;
  auto missing = f->readScalarAttribute("g", "scale");
  ASSERT_FALSE(missing);
  EXPECT_TRUE(contains(missing.error().message, "'scale' of 'g' not found")) << missing.error().message;
}

// An 8-bit image written and read a block at a time: blocks across chunk
// edges come back exactly, unwritten pixels are 0, blocks outside the image
// are errors naming the dataset, and a dataset of another type is refused.
TEST_F(H5Test, ImageBlocksRoundTrip) {
  const std::size_t R = 70, C = 45;
  std::vector<std::uint8_t> img(R * C);
  for (std::size_t i = 0; i < img.size(); ++i) img[i] = static_cast<std::uint8_t>((i * 131u + 7u) & 0xFF);
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    auto w = H5ImageWriter::create(*f, "g/image", R, C, 16);
    ASSERT_TRUE(w) << w.error().message;
    // Written in 16-row bands except the last 6 rows.
    for (std::size_t r0 = 0; r0 + 16 <= 64; r0 += 16) ASSERT_TRUE(w->write(r0, 0, 16, C, img.data() + r0 * C));
    auto out = w->write(60, 40, 11, 5, img.data());
    ASSERT_FALSE(out);
    EXPECT_TRUE(contains(out.error().message, "dataset 'g/image': rows 60..71, columns 40..45 outside its 70 x 45"))
        << out.error().message;
    auto twice = H5ImageWriter::create(*f, "g/image", R, C);
    ASSERT_FALSE(twice);
    EXPECT_TRUE(contains(twice.error().message, "already exists")) << twice.error().message;
    ASSERT_TRUE(f->write("g/numbers", H5Array{{2, 2}, {1, 2, 3, 4}}).ok());
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto r = H5ImageReader::open(*f, "g/image");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->rows(), R);
  EXPECT_EQ(r->cols(), C);
  std::vector<std::uint8_t> block(20 * 30, 99);
  ASSERT_TRUE(r->read(10, 7, 20, 30, block.data()));  // across chunk edges at rows 16 and columns 16, 32
  for (std::size_t y = 0; y < 20; ++y)
    for (std::size_t x = 0; x < 30; ++x) ASSERT_EQ(block[y * 30 + x], img[(10 + y) * C + 7 + x]) << y << ", " << x;
  std::vector<std::uint8_t> tail(6 * C, 99);
  ASSERT_TRUE(r->read(64, 0, 6, C, tail.data()));
  EXPECT_EQ(tail, std::vector<std::uint8_t>(6 * C, 0));  // never written
  auto past = r->read(0, 40, 1, 6, block.data());
  ASSERT_FALSE(past);
  EXPECT_TRUE(contains(past.error().message, "rows 0..1, columns 40..46 outside its 70 x 45")) << past.error().message;
  auto numbers = H5ImageReader::open(*f, "g/numbers");
  ASSERT_FALSE(numbers);
  EXPECT_TRUE(contains(numbers.error().message, "'g/numbers' is not a 2-D 8-bit unsigned image"))
      << numbers.error().message;
  auto missing = H5ImageReader::open(*f, "g/nothing");
  ASSERT_FALSE(missing);
  EXPECT_TRUE(contains(missing.error().message, "'g/nothing' not found")) << missing.error().message;
}

TEST_F(H5Test, ListGivesSortedLinkNames) {
  {
    auto f = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("zeta", H5Array{{}, {1}}).ok());
    ASSERT_TRUE(f->write("alpha", H5Array{{}, {2}}).ok());
    ASSERT_TRUE(f->write("flights/1007/mag_1_c", H5Array{{1}, {3}}).ok());
    ASSERT_TRUE(f->write("flights/1007/lat", H5Array{{1}, {4}}).ok());
    ASSERT_TRUE(f->writeString("flights/1007/Info", "x").ok());
    auto w = H5RowWriter::create(*f, "flights/1007/solution", 3);
    ASSERT_TRUE(w);
    ASSERT_TRUE(f->write("flights/1006/lat", H5Array{{1}, {5}}).ok());
  }
  auto f = H5File::open(path_);
  ASSERT_TRUE(f);
  auto root = f->list("/");
  ASSERT_TRUE(root) << root.error().message;
  EXPECT_EQ(*root, (std::vector<std::string>{"alpha", "flights", "zeta"}));
  auto root2 = f->list("");
  ASSERT_TRUE(root2);
  EXPECT_EQ(*root2, *root);
  auto flights = f->list("flights");
  ASSERT_TRUE(flights);
  EXPECT_EQ(*flights, (std::vector<std::string>{"1006", "1007"}));
  auto nested = f->list("/flights/1007");
  ASSERT_TRUE(nested) << nested.error().message;
  EXPECT_EQ(*nested, (std::vector<std::string>{"Info", "lat", "mag_1_c", "solution"}));
  auto not_group = f->list("flights/1007/lat");
  ASSERT_FALSE(not_group);
  EXPECT_TRUE(contains(not_group.error().message, "'flights/1007/lat' is not a group")) << not_group.error().message;
  auto missing = f->list("flights/2000");
  ASSERT_FALSE(missing);
  EXPECT_TRUE(contains(missing.error().message, "'flights/2000' not found")) << missing.error().message;
}

}  // namespace magvis::io
