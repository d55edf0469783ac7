#include "magvis/io/h5.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace magvis::io {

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

}  // namespace magvis::io
