// Camera model (seed §2.2.1): projection against OpenCV's, the inverse, the
// calibration file reader and its errors, the downward mount.
#include "magvis/vision/camera.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "magvis/core/constants.hpp"

namespace magvis::vision {
namespace {

Intrinsics distorted() {
  Intrinsics k = pinhole(640, 480, 60.0);
  k.fx = 560.0;
  k.fy = 555.0;
  k.cx = 321.3;
  k.cy = 238.7;
  k.dist = {-0.12, 0.03, 8e-4, -5e-4, -0.004};
  return k;
}

TEST(Camera, PinholeFromFieldOfView) {
  const Intrinsics k = pinhole(640, 480, 60.0);
  EXPECT_NEAR(k.hfov_rad(), 60.0 * constants::kDegToRad, 1e-12);
  EXPECT_DOUBLE_EQ(k.cx, 319.5);
  EXPECT_DOUBLE_EQ(k.cy, 239.5);
}

TEST(Camera, ProjectMatchesOpenCvWithDistortion) {
  const Intrinsics k = distorted();
  const Camera cam(k, Mounting{});
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(0.55 * U(rng) * 100.0, 0.4 * U(rng) * 100.0, 100.0 + 50.0 * U(rng));
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]);
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), K, D, ref);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Vec2 uv;
    ASSERT_TRUE(cam.project(Vec3(pts[i].x, pts[i].y, pts[i].z), uv));
    EXPECT_NEAR(uv.x(), ref[i].x, 1e-9);
    EXPECT_NEAR(uv.y(), ref[i].y, 1e-9);
  }
  Vec2 uv;
  EXPECT_FALSE(cam.project(Vec3(1.0, 1.0, -1.0), uv));
}

TEST(Camera, RayAndUndistortInvertProjection) {
  const Camera cam(distorted(), Mounting{});
  for (double v = 0.0; v <= 479.0; v += 39.9)
    for (double u = 0.0; u <= 639.0; u += 53.1) {
      const Vec3 r = cam.ray(Vec2(u, v));
      EXPECT_NEAR(r.norm(), 1.0, 1e-12);
      Vec2 back;
      ASSERT_TRUE(cam.project(7.0 * r, back));
      EXPECT_NEAR(back.x(), u, 1e-6);
      EXPECT_NEAR(back.y(), v, 1e-6);
      const Vec2 n = cam.undistort(Vec2(u, v));
      EXPECT_NEAR(n.x(), r.x() / r.z(), 1e-12);
      EXPECT_NEAR(n.y(), r.y() / r.z(), 1e-12);
    }
}

TEST(Camera, DownwardMountLooksDownWithTheImageTopForward) {
  const Mounting m = downwardMount(Vec3(1.0, 0.0, 0.5));
  EXPECT_TRUE((m.C_b_c * Vec3(0, 0, 1)).isApprox(Vec3(0, 0, 1)));   // optical axis = body down
  EXPECT_TRUE((m.C_b_c * Vec3(1, 0, 0)).isApprox(Vec3(0, 1, 0)));   // image right = body right
  EXPECT_TRUE((m.C_b_c * Vec3(0, -1, 0)).isApprox(Vec3(1, 0, 0)));  // image up = nose
  EXPECT_NEAR((m.C_b_c.transpose() * m.C_b_c - Mat3::Identity()).norm(), 0.0, 1e-15);
}

class CalibrationFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("magvis_camera_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const cv::Mat& K, const cv::Mat& D, bool with_matrix = true) {
    const std::string p = (dir_ / name).string();
    cv::FileStorage fs(p, cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480;
    if (with_matrix) fs << "camera_matrix" << K;
    fs << "distortion_coefficients" << D;
    fs.release();
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(CalibrationFile, ReadsWhatOpenCvWrites) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 600.5, 0, 322.25, 0, 598.75, 241.5, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.1, 0.02, 1e-3, -2e-3, 0.005);
  for (const char* name : {"cam.yaml", "cam.xml", "cam.json"}) {
    auto k = readCalibration(write(name, K, D));
    ASSERT_TRUE(k) << k.error().message;
    EXPECT_EQ(k->width, 640);
    EXPECT_EQ(k->height, 480);
    EXPECT_DOUBLE_EQ(k->fx, 600.5);
    EXPECT_DOUBLE_EQ(k->fy, 598.75);
    EXPECT_DOUBLE_EQ(k->cx, 322.25);
    EXPECT_DOUBLE_EQ(k->cy, 241.5);
    EXPECT_DOUBLE_EQ(k->dist[0], -0.1);
    EXPECT_DOUBLE_EQ(k->dist[3], -2e-3);
    EXPECT_DOUBLE_EQ(k->dist[4], 0.005);
  }
  // Four coefficients (no k3) and eight with zero rational terms are accepted.
  EXPECT_TRUE(readCalibration(write("four.yaml", K, (cv::Mat_<double>(1, 4) << -0.1, 0.02, 0, 0))));
  auto k8 = readCalibration(write("eight.yaml", K, (cv::Mat_<double>(8, 1) << -0.1, 0.02, 0, 0, 0.01, 0, 0, 0)));
  ASSERT_TRUE(k8);
  EXPECT_DOUBLE_EQ(k8->dist[4], 0.01);
}

TEST_F(CalibrationFile, ErrorsNameTheFileAndField) {
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 600, 0, 320, 0, 600, 240, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.1, 0.02, 0, 0, 0);
  const std::string missing = write("missing.yaml", K, D, false);
  auto e1 = readCalibration(missing);
  ASSERT_FALSE(e1);
  EXPECT_NE(e1.error().message.find(missing), std::string::npos);
  EXPECT_NE(e1.error().message.find("camera_matrix"), std::string::npos);

  const std::string bad = write("bad.yaml", (cv::Mat_<double>(2, 3) << 600, 0, 320, 0, 600, 240), D);
  auto e2 = readCalibration(bad);
  ASSERT_FALSE(e2);
  EXPECT_NE(e2.error().message.find(bad), std::string::npos);
  EXPECT_NE(e2.error().message.find("3x3"), std::string::npos);

  const std::string k4 = write("k4.yaml", K, (cv::Mat_<double>(1, 8) << -0.1, 0.02, 0, 0, 0, 0.3, 0, 0));
  auto e3 = readCalibration(k4);
  ASSERT_FALSE(e3);
  EXPECT_NE(e3.error().message.find(k4), std::string::npos);
  EXPECT_NE(e3.error().message.find("distortion_coefficients[5]"), std::string::npos);

  // Found by fuzz_calibration: OpenCV allocated the declared rows × cols
  // before reading a value (2147483647 × 5 doubles: 80 GiB); the size is
  // checked first, naming the file and the field.
  const std::string huge = (dir_ / "huge.yaml").string();
  std::ofstream(huge) << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                         "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                         "   data: [ 600., 0., 320., 0., 600., 240., 0., 0., 1. ]\n"
                         "distortion_coefficients: !!opencv-matrix\n   rows: 2147483647\n   cols: 5\n   dt: d\n"
                         "   data: [ -0.1, 0.02, 0., 0., 0. ]\n";
  auto e5 = readCalibration(huge);
  ASSERT_FALSE(e5);
  EXPECT_NE(e5.error().message.find(huge + ": field 'distortion_coefficients' declares rows 2147483647, cols 5"),
            std::string::npos)
      << e5.error().message;

  // Found by fuzz_calibration: a file whose root is not a map made OpenCV
  // throw from fs["image_width"] (isMap() asserted), out of readCalibration.
  for (const char* text : {"%YAML:1.0\n---\n42\n", "%YAML:1.0\n---\n[ 1, 2 ]\n"}) {
    const std::string scalar = (dir_ / "scalar.yaml").string();
    std::ofstream(scalar) << text;
    auto e6 = readCalibration(scalar);
    ASSERT_FALSE(e6) << text;
    EXPECT_NE(e6.error().message.find(scalar + ": "), std::string::npos) << e6.error().message;
  }

  // Found by fuzz_calibration (minimised): OpenCV 4.6's YAML parser threw
  // std::length_error (basic_string::_M_create) from FileStorage::open; and
  // it looped forever on a ':' after a matrix's rows. The file is no longer
  // parsed by OpenCV: both are refused naming the file.
  const std::string parser = (dir_ / "parser.yaml").string();
  std::ofstream(parser) << "%YAML:1.0ol:3\n   dt: d\n   :1.\n-- ]\n";
  auto e7 = readCalibration(parser);
  ASSERT_FALSE(e7);
  EXPECT_NE(e7.error().message.find(parser + ": missing field 'image_width'"), std::string::npos) << e7.error().message;
  const std::string loop = (dir_ / "loop.yaml").string();
  std::ofstream(loop) << "%YAML:1.054matrix\n   rows: 1\n  : [ -1.000, 1.0000000000e-01,\n"
                         "       1.0000000e-04, -2.0000000000000001e-04,\n       1.00000000000e-03 ]\n";
  auto e9 = readCalibration(loop);
  ASSERT_FALSE(e9);
  EXPECT_NE(e9.error().message.find(loop + ": "), std::string::npos) << e9.error().message;
  // Values that are not numbers, or fewer than declared, name the field.
  const std::string short_data = (dir_ / "short.yaml").string();
  std::ofstream(short_data) << "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1, 2]}\n"
                               "distortion_coefficients: [0, 0, 0, 0]\n";
  auto e10 = readCalibration(short_data);
  ASSERT_FALSE(e10);
  EXPECT_NE(e10.error().message.find(short_data + ": field 'camera_matrix' declares 3x3 but holds 2 values"),
            std::string::npos)
      << e10.error().message;

  // Found by fuzz_calibration: OpenCV 4.6's YAML parser looped forever on a
  // NUL byte in a key. The bytes are checked before OpenCV sees them.
  const std::string nul = (dir_ / "nul.yaml").string();
  {
    const char bytes[] = "%YAML:1.0\n---datage_width: 280\ni\x00"
                         "age_height: 480\nca-era_matrix: !m\xad"
                         "atrix\n   rows:4\n   \xad"
                         "t: ";
    std::ofstream(nul, std::ios::binary).write(bytes, sizeof bytes - 1);
  }
  auto e8 = readCalibration(nul);
  ASSERT_FALSE(e8);
  EXPECT_NE(e8.error().message.find(nul + ":3:2: control byte 0x00"), std::string::npos) << e8.error().message;

  auto e4 = readCalibration((dir_ / "none.yaml").string());
  ASSERT_FALSE(e4);
  EXPECT_NE(e4.error().message.find("none.yaml"), std::string::npos);
}

}  // namespace
}  // namespace magvis::vision
