// session/vision_tools: the vision tools as library calls on the ideal
// scenario's imagery — a reference window exported with its world file, its
// landmark database built, a frame rendered from a known pose and located
// against it; the refusals with their messages.
#include "magvis/session/vision_tools.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <filesystem>
#include <string>

#include "magvis/config/scenario_file.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/vision/camera.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::session {

namespace {

namespace c = magvis::constants;
namespace fs = std::filesystem;

// The ideal scenario: the camera sees the reference itself over flat ground,
// the world a PNG and its world file hold (the default's camera world is
// another epoch over hills: tests/CMakeLists.txt, app_vision_tools_another_epoch).
sim::Scenario defaultScenario() {
  auto sc = config::readScenario(std::string(MAGVIS_SOURCE_DIR) + "/scenarios/ideal.yaml");
  EXPECT_TRUE(sc.ok()) << sc.error().message;
  return sc.ok() ? *sc : sim::Scenario{};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// One reference window, database and frame for the whole suite (building the
// scenario's world takes a few seconds).
class VisionTools : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("magvis_vision_tools_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
    ReferenceRequest rr;
    rr.scenario = defaultScenario();
    rr.out = dir_ + "/ref.png";
    rr.centre_ne_m = Vec2(7500.0, 5500.0);
    rr.size_ne_m = Vec2(3000.0, 3000.0);
    auto ref = exportReference(rr);
    ASSERT_TRUE(ref.ok()) << ref.error().message;
    reference_ = new ReferenceReport(*ref);
    BuildDbRequest br;
    br.reference = rr.out;
    br.out = dir_ + "/lm.h5";
    auto db = buildLandmarkDb(br);
    ASSERT_TRUE(db.ok()) << db.error().message;
    db_ = new BuildDbReport(*db);
    FrameRequest fr;
    fr.scenario = rr.scenario;
    fr.out = dir_ + "/f.png";
    fr.at_neh_m = Vec3(7000.0, 6000.0, 400.0);
    fr.attitude_deg = Vec3(2.0, 1.0, 10.0);
    auto f = renderFrame(fr);
    ASSERT_TRUE(f.ok()) << f.error().message;
    frame_ = new FrameReport(*f);
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete db_;
    delete frame_;
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void SetUp() override { ASSERT_TRUE(reference_ && db_ && frame_) << "the suite's setup failed"; }

  // The frame's locate request with the truth as the prior (navigation-grade attitude).
  static LocateRequest truthPrior() {
    LocateRequest r;
    r.frame = frame_->out;
    r.db = db_->out;
    r.camera = frame_->calibration;
    r.prior_lat_deg = frame_->pose.lat_rad * c::kRadToDeg;
    r.prior_lon_deg = frame_->pose.lon_rad * c::kRadToDeg;
    r.prior_h_m = frame_->pose.h_m;
    r.sigma_m = 10.0;
    r.attitude_deg = frame_->attitude_deg;
    r.tilt_sigma_deg = 0.01;
    r.lever_arm_m = frame_->lever_arm_m;
    return r;
  }

  static inline std::string dir_;
  static inline ReferenceReport* reference_ = nullptr;
  static inline BuildDbReport* db_ = nullptr;
  static inline FrameReport* frame_ = nullptr;
};

}  // namespace

// GIVEN a 3 km window of the default scenario's reference imagery, its landmark
// database and a frame rendered 400 m above (7000, 6000) m with roll 2, pitch 1,
// yaw 10 deg WHEN the frame is located with the true pose as the prior
// THEN the fix is accepted and within 1 m of the true camera-carrier position
// horizontally (2 m vertically), and the printout shows it.
TEST_F(VisionTools, LocatesARenderedFrameWithinAMetre) {
  EXPECT_FALSE(reference_->world_file.empty());
  EXPECT_TRUE(fs::exists(reference_->world_file));
  EXPECT_EQ(db_->grid.tileRows(), 6);
  EXPECT_EQ(db_->grid.tileCols(), 6);
  EXPECT_GT(db_->landmarks, 1000u);
  auto info = describeLandmarkDb(db_->out);
  ASSERT_TRUE(info.ok()) << info.error().message;
  EXPECT_EQ(info->landmarks, db_->landmarks);
  EXPECT_TRUE(contains(text(*info), "landmarks   " + std::to_string(db_->landmarks) + " (orb)"));

  auto r = locateFrame(truthPrior());
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->result.accepted()) << text(*r);
  const PositionFix& fix = r->result.fix;
  const Vec3 e = geo::llaToNed(geo::Lla{fix.lat_rad, fix.lon_rad, fix.h_m}, frame_->pose);
  EXPECT_LT(std::hypot(e.x(), e.y()), 1.0) << text(*r);
  EXPECT_LT(std::abs(e.z()), 2.0) << text(*r);
  EXPECT_TRUE(contains(text(*r), "outcome     accepted\n")) << text(*r);
  EXPECT_TRUE(contains(text(*r), "from prior  N ")) << text(*r);
}

// GIVEN the same frame WHEN the prior is 39.06, -95.40 with a 3 km sigma
// THEN it is declined before any image work (a report, not an error) and the
// printout has no fix.
TEST_F(VisionTools, DeclinesAFarWidePrior) {
  LocateRequest q = truthPrior();
  q.prior_lat_deg = 39.06;
  q.prior_lon_deg = -95.40;
  q.sigma_m = 3000.0;
  q.attitude_deg = Vec3::Zero();
  q.tilt_sigma_deg = 0.5;
  q.lever_arm_m = Vec3::Zero();
  auto r = locateFrame(q);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->result.outcome, vision::FixOutcome::kPriorTooWide);
  EXPECT_TRUE(contains(text(*r), "outcome     prior_too_wide\n")) << text(*r);
  EXPECT_FALSE(contains(text(*r), "fix         ")) << text(*r);
}

// Refusals name the file and what is wrong; nothing is written.
TEST_F(VisionTools, RefusesBadInputsWithTheirMessages) {
  // A camera calibration of another size than the frame.
  const std::string cal = dir_ + "/small.yaml";
  ASSERT_TRUE(vision::writeCalibration(cal, vision::pinhole(320, 240, 60.0)).ok());
  LocateRequest q = truthPrior();
  q.camera = cal;
  auto r = locateFrame(q);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, frame_->out + ": the frame is " + std::to_string(frame_->cols) + " x " +
                                   std::to_string(frame_->rows) + " pixels, the camera 320 x 240");

  // An image without a world file.
  const std::string noworld = dir_ + "/noworld.png";
  fs::copy_file(frame_->out, noworld, fs::copy_options::overwrite_existing);
  BuildDbRequest b;
  b.reference = noworld;
  b.out = dir_ + "/x.h5";
  auto db = buildLandmarkDb(b);
  ASSERT_FALSE(db.ok());
  EXPECT_TRUE(contains(db.error().message, "noworld.png: no world file beside the image (tried "))
      << db.error().message;
  EXPECT_FALSE(fs::exists(b.out));
  b.reference = reference_->out;
  b.detector = "surf";
  auto bad = buildLandmarkDb(b);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(contains(bad.error().message, "--detector: ")) << bad.error().message;

  // A window that leaves the scenario's imagery.
  ReferenceRequest rr;
  rr.scenario = defaultScenario();
  rr.out = dir_ + "/far.png";
  rr.centre_ne_m = Vec2(-500000.0, 0.0);
  auto far = exportReference(rr);
  ASSERT_FALSE(far.ok());
  EXPECT_TRUE(contains(far.error().message, "--centre/--size: the window leaves the scenario's imagery ("))
      << far.error().message;
  EXPECT_FALSE(fs::exists(rr.out));
}

namespace {

// CRC-32 (ISO 3309, PNG's chunk check), bit by bit.
std::uint32_t crc32(const std::string& bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

void putBigEndian(std::string& s, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + static_cast<std::size_t>(k)] = static_cast<char>((v >> (24 - 8 * k)) & 0xFF);
}

}  // namespace

// GIVEN a 1 x 1 frame (a cv::Exception in ORB's pyramid resize before), a PNG
// whose header says 20000 x 20000 pixels (decoding it needs 400 MB: under a
// memory limit, an abort), and priors at latitude 200 deg or with a NaN sigma
// WHEN located THEN each is refused up front naming the file or option and the
// value, before the database is read (it does not exist here).
TEST(VisionToolsHostile, RefusesTinyAndHugeFramesAndBadPriorsUpFront) {
  const std::string dir = (fs::temp_directory_path() / ("magvis_vt_hostile_" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  LocateRequest q;
  q.db = dir + "/no_such_db.h5";
  q.prior_lat_deg = 39.05;
  q.prior_lon_deg = -95.45;
  q.prior_h_m = 400.0;

  q.frame = dir + "/one.png";
  ASSERT_TRUE(vision::writeImageFile(q.frame, vision::GrayImage(1, 1, 128)).ok());
  auto r = locateFrame(q);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, q.frame + ": the frame is 1 x 1 pixels; the matcher needs at least 64 x 64 (ORB "
                                         "ignores 31 pixels at each edge of each pyramid level)");

  // A 64 x 64 PNG whose IHDR (width, height at bytes 16..23, CRC after) says 20000 x 20000.
  q.frame = dir + "/huge.png";
  ASSERT_TRUE(vision::writeImageFile(q.frame, vision::GrayImage(64, 64, 128)).ok());
  {
    std::ifstream in(q.frame, std::ios::binary);
    std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_EQ(png.substr(12, 4), "IHDR");
    putBigEndian(png, 16, 20000);
    putBigEndian(png, 20, 20000);
    putBigEndian(png, 29, crc32(png.substr(12, 17)));
    std::ofstream(q.frame, std::ios::binary | std::ios::trunc) << png;
  }
  r = locateFrame(q);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, q.frame + ": the image is 20000 x 20000 pixels (4e+08); at most 1e+08 pixels are "
                                         "read (tile larger imagery: docs/vision.md)");

  q.frame = dir + "/one.png";
  q.prior_lat_deg = 200.0;
  r = locateFrame(q);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "--prior 200,-95.45,400: expected a latitude within ±90 deg (the poles excluded), a "
                               "longitude within ±360 deg and a height of -10 km .. 100 km");
  q.prior_lat_deg = 90.0;
  EXPECT_FALSE(locateFrame(q).ok());
  q.prior_lat_deg = 39.05;
  q.sigma_m = std::nan("");
  r = locateFrame(q);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "--sigma nan: expected a finite prior 1 sigma > 0 m");
  fs::remove_all(dir);
}

TEST(VisionToolsNumbers, ParsesExactlyNFiniteNumbers) {
  auto ok = parseNumbers("--centre", "7500,-5.5e2", 2);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(*ok, (std::vector<double>{7500.0, -550.0}));
  auto few = parseNumbers("--prior", "1,2", 3);
  ASSERT_FALSE(few.ok());
  EXPECT_EQ(few.error().message, "--prior '1,2': expected 3 comma-separated numbers");
  auto word = parseNumbers("--at", "1,x,3", 3);
  ASSERT_FALSE(word.ok());
  EXPECT_EQ(word.error().message, "--at '1,x,3': 'x' is not a number");
  auto empty = parseNumbers("--at", "1,,3", 3);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().message, "--at '1,,3': '' is not a number");
  auto inf = parseNumbers("--size", "inf,1", 2);
  ASSERT_FALSE(inf.ok());
  EXPECT_EQ(inf.error().message, "--size 'inf,1': 'inf' is not a number");
}

}  // namespace magvis::session
