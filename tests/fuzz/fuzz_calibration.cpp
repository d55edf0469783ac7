// libFuzzer entry: any bytes as an OpenCV camera calibration file (YAML, JSON or
// XML, told apart by the content; vision/camera.hpp), read as
// `magvis vision` reads --camera, and the camera it gives used: projection of
// the optical axis, the ray through the principal point and the corners.
// Seeds: fuzz_seeds calibration.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "magvis/vision/camera.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string p = fuzz::writeScratch("camera.yml", data, size);
  auto k = vision::readCalibration(p);
  fuzz::checkError(k);
  if (!k) return 0;
  const vision::Camera cam(*k, vision::downwardMount());
  Vec2 uv;
  (void)cam.project(Vec3(0.1, -0.2, 1.0), uv);
  for (const Vec2& px : {Vec2(k->cx, k->cy), Vec2(0.0, 0.0), Vec2(k->width - 1.0, k->height - 1.0)}) {
    (void)cam.ray(px);
    (void)cam.undistort(px);
  }
  (void)k->hfov_rad();
  return 0;
}
