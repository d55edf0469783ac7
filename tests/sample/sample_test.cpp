// The sample vocabulary (sample/sample.hpp): the canonical order of samples
// with equal times, defined once, and the sensor of each alternative.
#include "magvis/sample/sample.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace magvis {
namespace {

Time ms(std::int64_t v) { return Time::fromNanoseconds(v * 1'000'000); }

TEST(SampleKey, OrdersByTimeThenKindThenSensorId) {
  PositionFix fix2;
  fix2.t = ms(10);
  fix2.source = 2;
  PositionFix fix1 = fix2;
  fix1.source = 1;
  TruthSample truth;
  truth.t = ms(10);
  CameraFrameInfo cam;
  cam.t = ms(10);
  // Given in scrambled order; sorted by key they come out canonical.
  std::vector<FlightItem> items{FlightItem(cam),
                                FlightItem(Sample(fix2)),
                                FlightItem(Sample(VectorMagSample{ms(10), Vec3::Zero(), 1})),
                                FlightItem(Sample(ScalarMagSample{ms(10), 0.0, 2})),
                                FlightItem(Sample(ScalarMagSample{ms(10), 0.0, 1})),
                                FlightItem(Sample(BaroSample{ms(10), 0.0})),
                                FlightItem(truth),
                                FlightItem(Sample(ImuSample{ms(10), ms(10), Vec3::Zero(), Vec3::Zero()})),
                                FlightItem(Sample(fix1)),
                                FlightItem(Sample(BaroSample{ms(9), 0.0}))};
  std::stable_sort(items.begin(), items.end(),
                   [](const FlightItem& a, const FlightItem& b) { return keyOf(a) < keyOf(b); });
  const std::vector<std::pair<std::uint8_t, std::uint32_t>> expected{
      {canonicalRank<BaroSample>(), 0},      {canonicalRank<ImuSample>(), 0},
      {canonicalRank<TruthSample>(), 0},     {canonicalRank<BaroSample>(), 0},
      {canonicalRank<ScalarMagSample>(), 1}, {canonicalRank<ScalarMagSample>(), 2},
      {canonicalRank<VectorMagSample>(), 1}, {canonicalRank<PositionFix>(), 1},
      {canonicalRank<PositionFix>(), 2},     {canonicalRank<CameraFrameInfo>(), 1}};
  ASSERT_EQ(items.size(), expected.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    EXPECT_EQ(keyOf(items[i]).rank, expected[i].first) << "item " << i;
    EXPECT_EQ(keyOf(items[i]).id, expected[i].second) << "item " << i;
  }
  EXPECT_EQ(keyOf(items[0]).t, ms(9));
  // The ranks themselves: IMU and external INS first, the camera last.
  EXPECT_EQ(canonicalRank<ImuSample>(), canonicalRank<InsSolutionSample>());
  EXPECT_LT(canonicalRank<ImuSample>(), canonicalRank<TruthSample>());
  EXPECT_LT(canonicalRank<TruthSample>(), canonicalRank<BaroSample>());
  EXPECT_LT(canonicalRank<PositionFix>(), canonicalRank<CameraFrameInfo>());
}

TEST(Sensor, IsTheAlternativeOfTheSample) {
  EXPECT_EQ(sensorOf(Sample(ImuSample{})), Sensor::kImu);
  EXPECT_EQ(sensorOf(Sample(ScalarMagSample{})), Sensor::kScalarMag);
  EXPECT_EQ(sensorOf(Sample(VectorMagSample{})), Sensor::kVectorMag);
  EXPECT_EQ(sensorOf(Sample(BaroSample{})), Sensor::kBaro);
  EXPECT_EQ(sensorOf(Sample(PositionFix{})), Sensor::kPositionFix);
  EXPECT_EQ(sensorOf(Sample(InsSolutionSample{})), Sensor::kInsSolution);
  EXPECT_STREQ(toString(Sensor::kPositionFix), "position_fix");
  EXPECT_EQ(static_cast<std::size_t>(Sensor::kCount), std::variant_size_v<Sample>);
}

}  // namespace
}  // namespace magvis
