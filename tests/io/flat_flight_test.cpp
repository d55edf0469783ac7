#include "magvis/io/flat_flight.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <unistd.h>

#include "magvis/io/h5.hpp"

namespace magvis::io {

class FlatFlightTest : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_flat_test_" + std::to_string(::getpid()) + ".h5"))
                          .string();
  void TearDown() override { std::remove(path_.c_str()); }
};

TEST_F(FlatFlightTest, WritesAndReadsRootColumns) {
  FlatColumns f;
  f.tt = VecX::LinSpaced(11, 100.0, 101.0);
  f.columns = {{"mag_1_uc", VecX::LinSpaced(11, 50000.0, 50010.0)}, {"flux_a_x", VecX::Constant(11, -3.5)}};
  ASSERT_TRUE(writeFlatColumns(path_, f).ok());
  auto r = readFlatColumns(path_, {"flux_a_x", "mag_1_uc"});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->tt, f.tt);
  EXPECT_EQ((*r)["mag_1_uc"], f.columns[0].second);
  EXPECT_EQ(r->columns[0].first, "flux_a_x");
  EXPECT_THROW((void)(*r)["lat"], std::out_of_range);
}

TEST_F(FlatFlightTest, ErrorsNameFileAndDataset) {
  {
    auto h = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(h.ok());
    ASSERT_TRUE(h->write("/tt", H5Array{{5}, {0, 1, 2, 3, 4}}).ok());
    ASSERT_TRUE(h->write("/short", H5Array{{4}, {0, 1, 2, 3}}).ok());
    ASSERT_TRUE(h->write("/grid", H5Array{{5, 2}, std::vector<double>(10, 0.0)}).ok());
  }
  auto missing = readFlatColumns(path_, {"mag_1_uc"});
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message, path_ + ": no dataset 'mag_1_uc'");
  auto shorter = readFlatColumns(path_, {"short"});
  ASSERT_FALSE(shorter.ok());
  EXPECT_EQ(shorter.error().message, path_ + ": dataset 'short' has 4 samples, 'tt' has 5");
  auto grid = readFlatColumns(path_, {"grid"});
  ASSERT_FALSE(grid.ok());
  EXPECT_NE(grid.error().message.find("'grid' is not one-dimensional"), std::string::npos);
  {
    auto h = H5File::open(path_, H5File::Mode::kTruncate);
    ASSERT_TRUE(h->write("/time", H5Array{{2}, {0, 1}}).ok());
  }
  auto no_tt = readFlatColumns(path_, {});
  ASSERT_FALSE(no_tt.ok());
  EXPECT_NE(no_tt.error().message.find("no dataset 'tt'"), std::string::npos);
}

TEST(TimeBase, RateGapsAndReversals) {
  VecX tt(8);
  tt << 0.0, 0.1, 0.2, 0.3, 0.7, 0.8, 0.9, 1.0;
  auto b = timeBase(tt, "f.h5");
  ASSERT_TRUE(b.ok());
  EXPECT_NEAR(b->rate_Hz, 10.0, 1e-9);
  EXPECT_EQ(b->gaps, 1u);
  EXPECT_DOUBLE_EQ(b->first_gap_s, 0.3);
  tt[5] = 0.7;
  auto rev = timeBase(tt, "f.h5");
  ASSERT_FALSE(rev.ok());
  EXPECT_EQ(rev.error().message, "f.h5: time does not increase at tt[5] = 0.7 (previous 0.7)");
  tt[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(timeBase(tt, "f.h5").error().message.find("tt[5] is nan"), std::string::npos);
}

TEST(TimeSegment, SelectsInclusiveRangeAndRefusesOutside) {
  const VecX tt = VecX::LinSpaced(101, 0.0, 10.0);
  auto s = timeSegment(tt, 2.0, 3.0, "f.h5");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->first, 20);
  EXPECT_EQ(s->second, 31);
  EXPECT_NE(timeSegment(tt, 3.0, 2.0, "f.h5").error().message.find("is empty"), std::string::npos);
  EXPECT_NE(timeSegment(tt, 5.0, 12.0, "f.h5").error().message.find("reaches outside the record (0 to 10 s)"),
            std::string::npos);
}

}  // namespace magvis::io
