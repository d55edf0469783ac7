// The vision aid's frame sources: a folder of image files listed in
// frames.csv, and its refusals naming the file, line, column and value.
#include "magvis/session/vision_aid.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <fstream>

#include "magvis/vision/reference.hpp"

namespace magvis::session {

namespace {

namespace fs = std::filesystem;

class FrameFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_frames_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }
  fs::path dir_;
};

vision::GrayImage ramp(int rows, int cols, int step) {
  vision::GrayImage g(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) g.at(r, c) = static_cast<std::uint8_t>((r * step + c) % 256);
  return g;
}

}  // namespace

// GIVEN two PNG frames listed with their exposure times THEN the frame of each
// time is its file's pixels, exactly; a time not listed is an error naming it.
TEST_F(FrameFolderTest, ReadsTheFrameOfEachExposureTime) {
  ASSERT_TRUE(vision::writeImageFile((dir_ / "a.png").string(), ramp(48, 64, 1)).ok());
  ASSERT_TRUE(vision::writeImageFile((dir_ / "b.png").string(), ramp(48, 64, 3)).ok());
  write("frames.csv", "t_s,file\n10.5,a.png\n11.5,b.png\n");
  auto f = FrameFolder::open(dir_.string());
  ASSERT_TRUE(f.ok()) << f.error().message;
  ASSERT_EQ((*f)->times().size(), 2u);
  CameraFrameInfo info;
  info.t = Time::fromSeconds(11.5);
  auto fr = (*f)->frame(info, std::nullopt);
  ASSERT_TRUE(fr.ok()) << fr.error().message;
  EXPECT_EQ(fr->image.px, ramp(48, 64, 3).px);
  EXPECT_FALSE(fr->scene.known);
  info.t = Time::fromSeconds(12.0);
  auto missing = (*f)->frame(info, std::nullopt);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no frame at t = 12"), std::string::npos) << missing.error().message;
}

TEST_F(FrameFolderTest, RefusesABadListNamingLineColumnAndValue) {
  write("frames.csv", "time,file\n");
  auto a = FrameFolder::open(dir_.string());
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("frames.csv: line 1"), std::string::npos) << a.error().message;
  write("frames.csv", "t_s,file\n1.0,a.png\nabc,b.png\n");
  auto b = FrameFolder::open(dir_.string());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("line 3, column t_s: 'abc'"), std::string::npos) << b.error().message;
  write("frames.csv", "t_s,file\n2.0,a.png\n1.0,b.png\n");
  auto c = FrameFolder::open(dir_.string());
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("line 3, column t_s: 1.0 s is not after the previous frame"), std::string::npos)
      << c.error().message;
  auto d = FrameFolder::open((dir_ / "absent").string());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("absent/frames.csv: cannot be read"), std::string::npos) << d.error().message;
}

// The georeferencing error a block of the reference mosaic gives every fix in
// it: fused as independent, the filter's 1σ shrinks as 1/√n under an error
// that stays; fused with fusedFixCovariance, NEES(2) stays near 2.
// A Monte Carlo of a 2-D position filter (a random walk of 0.05 m per
// step: the INS between fixes) fusing a fix every 60 m along 20 km of
// 2 km blocks, each block off by N(0, 0.5²) m per axis, each fix by its own
// N(0, 0.4²) m; the NEES(2) averaged over the last 15 km of 200 flights.
namespace {
double meanNees2(bool shared, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const double sg = 0.5, sw = 0.4, step = 60.0, block = 2000.0, q = 0.05 * 0.05;
  double sum = 0.0;
  int n = 0;
  for (int run = 0; run < 200; ++run) {
    Vec2 truth = Vec2::Zero(), est = Vec2::Zero(), bias(sg * g(rng), sg * g(rng));
    Mat2 P = Mat2::Identity() * 25.0;
    truth = Vec2(5.0 * g(rng), 5.0 * g(rng));
    int current = 0;
    for (double s = 0.0; s < 20000.0; s += step) {
      if (static_cast<int>(s / block) != current) {
        current = static_cast<int>(s / block);
        bias = Vec2(sg * g(rng), sg * g(rng));
      }
      truth += Vec2(std::sqrt(q) * g(rng), std::sqrt(q) * g(rng));
      P += q * Mat2::Identity();
      const Vec2 z = truth + bias + Vec2(sw * g(rng), sw * g(rng));
      Mat3 own = Mat3::Identity() * (sw * sw + sg * sg);
      const Mat3 R3 = shared && s > 0.0 ? fusedFixCovariance(own, step, block, sg) : own;
      const Mat2 R = R3.topLeftCorner<2, 2>();
      const Mat2 K = P * (P + R).inverse();
      est += K * (z - est);
      P = (Mat2::Identity() - K) * P;
      if (s >= 5000.0) {
        const Vec2 e = truth - est;
        sum += e.dot(P.inverse() * e);
        ++n;
      }
    }
  }
  return sum / n;
}
}  // namespace

TEST(FusedFixCovariance, CountsTheFixesThatShareAGeoreferencingError) {
  const Mat3 own = Mat3::Identity() * 0.41;  // 0.4² own + 0.5² georeferencing
  // 2000 m at 50 m: 40 fixes; the horizontal block carries 0.5² 40 times.
  const Mat3 f = fusedFixCovariance(own, 50.0, 2000.0, 0.5);
  EXPECT_NEAR(f(0, 0), 0.41 + 39.0 * 0.25, 1e-12);
  EXPECT_NEAR(f(1, 1), 0.41 + 39.0 * 0.25, 1e-12);
  EXPECT_EQ(f(2, 2), 0.41);  // the height is not the reference's
  EXPECT_EQ(f(0, 1), 0.0);
  EXPECT_EQ(fusedFixCovariance(own, 2500.0, 2000.0, 0.5), own);  // farther than the error's length
  EXPECT_EQ(fusedFixCovariance(own, 50.0, 0.0, 0.5), own);       // independent from fix to fix
  EXPECT_EQ(fusedFixCovariance(own, 50.0, 2000.0, 0.0), own);
  EXPECT_NEAR(fusedFixCovariance(own, 0.0, 2000.0, 0.5)(0, 0), 0.41 + 99.0 * 0.25, 1e-12);  // at most 100 fixes
  // The filter's consistency: NEES(2) near its 2 degrees of freedom with the
  // shared error counted, far above without (measured 1.79 and 11.9).
  const double with = meanNees2(true, 7), without = meanNees2(false, 7);
  std::printf("NEES(2): %.2f with the shared georeferencing error counted, %.2f without\n", with, without);
  EXPECT_GT(with, 1.5);
  EXPECT_LT(with, 2.6);
  EXPECT_GT(without, 5.0);
}

}  // namespace magvis::session
