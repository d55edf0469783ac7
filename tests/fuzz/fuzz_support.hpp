#pragma once
// What the file fuzzers share: a scratch folder per process (in /dev/shm when
// it exists, else the temporary folder) where the input bytes become the
// files a reader takes by path, and the split of one input into several
// files.
//
// What counts as a finding: magvis reports bad data as a Result holding an
// Error (core/result.hpp); no reader throws for bad data. So nothing is caught
// here: an exception that leaves a reader (std::bad_alloc, std::length_error,
// std::out_of_range, magvis::AssertionError — a broken invariant, not bad
// data — or anything else) terminates the process, and libFuzzer records the
// input, as it does for a sanitizer report. An Error with an empty message is
// a finding too (errors must say what failed).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"

namespace magvis::fuzz {

/// The process's scratch folder (created on first use, removed at exit).
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = base / ("magvis_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(scratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes `size` bytes to `name` in the scratch folder (replacing it); its path.
inline std::string writeScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string p = (scratchDir() / name).string();
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (f == nullptr || (size > 0 && std::fwrite(data, 1, size, f) != size)) {
    std::perror(p.c_str());
    std::abort();  // the harness, not the reader: stop rather than fuzz nothing
  }
  std::fclose(f);
  return p;
}

inline std::string writeScratch(const std::string& name, const std::string& text) {
  return writeScratch(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

/// The input cut at every `separator` byte (n separators: n + 1 parts).
inline std::vector<std::string> splitInput(const std::uint8_t* data, std::size_t size, char separator) {
  std::vector<std::string> parts(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (static_cast<char>(data[i]) == separator)
      parts.emplace_back();
    else
      parts.back().push_back(static_cast<char>(data[i]));
  }
  return parts;
}

/// An Error must say what failed. With MAGVIS_FUZZ_VERBOSE set (replaying one
/// input by hand), every Error is printed, and "ok" for a success.
template <typename T>
void checkError(const Result<T>& r) {
  static const bool verbose = std::getenv("MAGVIS_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "%s\n", r.ok() ? "ok" : r.error().message.c_str());
  if (!r.ok() && r.error().message.empty()) {
    std::fprintf(stderr, "an Error without a message\n");
    std::abort();
  }
}

}  // namespace magvis::fuzz
