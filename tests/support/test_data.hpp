#pragma once
// The reference data the tests read, vendored in the repository (so a fresh
// clone runs every conformance test): tests/data/ (MagNav.jl vectors, NOAA's
// WMM test values; provenance in tests/data/PROVENANCE.md) and the bundled
// magnetic model folder data/magnetic/. A missing file fails the test: it is
// part of the repository.
#include <filesystem>
#include <string>

namespace magvis::test {

/// A file under tests/data/ (e.g. "magnavjl/tl.h5").
inline std::string testData(const std::string& rel) {
  return (std::filesystem::path(MAGVIS_TEST_DATA_DIR) / rel).string();
}

/// The bundled magnetic model folder (data/magnetic: wmm2025 in GeographicLib's format).
inline std::string bundledMagneticDir() { return (std::filesystem::path(MAGVIS_DATA_DIR) / "magnetic").string(); }

}  // namespace magvis::test

/// `var` = the path of tests/data/`rel`; fails the test (and returns) when it is absent.
#define MAGVIS_TEST_DATA(var, rel)                       \
  const std::string var = ::magvis::test::testData(rel); \
  if (!std::filesystem::exists(var)) FAIL() << "test data file " << var << " is missing from the repository"
