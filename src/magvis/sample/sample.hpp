#pragma once
// The sample vocabulary (ARCHITECTURE.md §1): one variant of every sensor
// sample the engine takes, the sensor kinds, the canonical order of samples
// with equal times, and the SampleSource interface through which a flight's
// samples come in, whatever they come from (the simulator, a recorded
// flight read in chunks, the network).
//
// The canonical order, defined here once: by time, then at one time
//   IMU (or external INS), truth, barometer, scalar magnetometer,
//   vector magnetometer, position fix, camera exposure,
// then by sensor id. It is the order the simulator emits one epoch in and a
// recorder writes it in; the engine's delayed-measurement history keeps its
// samples in it, and the flight readers merge their streams by it.
#include <cstdint>
#include <optional>
#include <type_traits>
#include <variant>

#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/sample/samples.hpp"

namespace magvis {

/// Every sample the engine takes (Engine::push).
using Sample = std::variant<ImuSample, ScalarMagSample, VectorMagSample, BaroSample, PositionFix, InsSolutionSample>;

/// The sensor of a sample: the index of its alternative in Sample.
enum class Sensor : std::uint8_t { kImu, kScalarMag, kVectorMag, kBaro, kPositionFix, kInsSolution, kCount };

inline const char* toString(Sensor s) {
  switch (s) {
    case Sensor::kImu: return "imu";
    case Sensor::kScalarMag: return "scalar_mag";
    case Sensor::kVectorMag: return "vector_mag";
    case Sensor::kBaro: return "baro";
    case Sensor::kPositionFix: return "position_fix";
    case Sensor::kInsSolution: return "ins_solution";
    case Sensor::kCount: break;
  }
  return "?";
}

inline Sensor sensorOf(const Sample& s) { return static_cast<Sensor>(s.index()); }

/// One item of a flight as a source gives it: a sensor sample, the truth (for
/// evaluation only, never fused) or a camera exposure (its pixels come from a
/// frame source).
using FlightItem = std::variant<Sample, TruthSample, CameraFrameInfo>;

/// The place of a kind in the canonical order at one time (lower first).
template <class T>
constexpr std::uint8_t canonicalRank() {
  if constexpr (std::is_same_v<T, ImuSample> || std::is_same_v<T, InsSolutionSample>) return 0;
  if constexpr (std::is_same_v<T, TruthSample>) return 1;
  if constexpr (std::is_same_v<T, BaroSample>) return 2;
  if constexpr (std::is_same_v<T, ScalarMagSample>) return 3;
  if constexpr (std::is_same_v<T, VectorMagSample>) return 4;
  if constexpr (std::is_same_v<T, PositionFix>) return 5;
  if constexpr (std::is_same_v<T, CameraFrameInfo>) return 6;
}

/// The sort key of a sample or item: time, rank, sensor id.
struct SampleKey {
  Time t;
  std::uint8_t rank = 0;
  std::uint32_t id = 0;
  bool operator<(const SampleKey& o) const {
    if (t != o.t) return t < o.t;
    if (rank != o.rank) return rank < o.rank;
    return id < o.id;
  }
  bool operator==(const SampleKey& o) const { return t == o.t && rank == o.rank && id == o.id; }
};

/// The key of one value of any sample or item type.
template <class T>
SampleKey keyOfValue(const T& x) {
  std::uint32_t id = 0;
  if constexpr (std::is_same_v<T, ScalarMagSample> || std::is_same_v<T, VectorMagSample>) id = x.sensor;
  if constexpr (std::is_same_v<T, PositionFix>) id = x.source;
  if constexpr (std::is_same_v<T, CameraFrameInfo>) id = x.camera;
  return SampleKey{x.t, canonicalRank<T>(), id};
}

inline SampleKey keyOf(const Sample& s) {
  return std::visit([](const auto& x) { return keyOfValue(x); }, s);
}
inline SampleKey keyOf(const FlightItem& item) {
  return std::visit(
      [](const auto& x) {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, Sample>)
          return keyOf(x);
        else
          return keyOfValue(x);
      },
      item);
}

/// A flight's items, one at a time, in the canonical order.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  /// The next item; none at the end of the flight. An error (a bad row, a
  /// failed read) names where it is; the source is at its end after it.
  virtual Result<std::optional<FlightItem>> next() = 0;
};

}  // namespace magvis
