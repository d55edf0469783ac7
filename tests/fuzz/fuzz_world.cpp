// libFuzzer entry: any bytes as the world file (.pgw: A, D, B, E, C, F) of a
// reference image (vision/reference.hpp), read through readReference as
// `magvis vision` reads --reference: in degrees, and in metres of UTM zone 15
// north; the imagery it gives is used (pixel to latitude/longitude and back,
// ground sample distance, a region). The 8 × 8 PNG beside it is fixed.
// Seeds: fuzz_seeds world.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "fuzz_support.hpp"
#include "magvis/vision/reference.hpp"
#include "magvis/vision/vision_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  static const std::string image = [] {
    const std::string p = (fuzz::scratchDir() / "ref.png").string();
    vision::GrayImage g(8, 8, 100);
    for (int r = 0; r < 8; ++r) g.at(r, r) = 250;
    if (!vision::writeImageFile(p, g)) std::abort();
    return p;
  }();
  fuzz::writeScratch("ref.pgw", data, size);
  for (const int zone : {0, 15}) {
    auto ref = vision::readReference(image, 4, zone, true);
    fuzz::checkError(ref);
    if (!ref) continue;
    const vision::ReferenceImagery& im = **ref;
    const vision::GeoReference& g = im.georef();
    for (const Vec2& px : {Vec2(0.0, 0.0), Vec2(3.5, 3.5), Vec2(7.0, 7.0), Vec2(-20.0, 40.0)}) {
      double lat = 0.0, lon = 0.0;
      g.toLatLon(px.x(), px.y(), lat, lon);
      (void)g.toPixel(lat, lon);
      (void)g.gsdAt(px.x(), px.y());
      (void)g.heightAt(px.x(), px.y());
    }
    (void)im.region(2, 2, 8, 8);
    fuzz::checkError(im.status());
  }
  return 0;
}
