#pragma once
// Output files that never look complete before they are. A file is written
// under `<path>.partial` and renamed to `path` by commit(): rename(2) replaces
// an existing `path` in one step, so until then an earlier `path` is left as
// it was, and a writer that is killed or fails leaves at most a file whose
// name says it is partial. No fsync: this guards against an interrupted or
// failed writer, not against a power cut. Destroyed without commit(), the
// partial file is removed, unless keep() asked for it to stay (the data of an
// interrupted command, under its partial name).
#include <fstream>
#include <optional>
#include <string>

#include "magvis/core/result.hpp"

namespace magvis {

class PartialFile {
 public:
  static constexpr const char* kSuffix = ".partial";
  /// The partial name of `path`; a stale `<path>.partial` is removed.
  explicit PartialFile(std::string path);
  PartialFile(PartialFile&& o) noexcept;
  PartialFile& operator=(PartialFile&& o) noexcept;
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;
  ~PartialFile();

  const std::string& path() const { return path_; }
  /// Where the writer writes: `<path>.partial`.
  const std::string& partialPath() const { return partial_; }
  /// Renames the partial file (closed by its writer first) to path().
  Result<void> commit();
  /// Leaves the partial file under its partial name when this is destroyed.
  void keep() { state_ = State::kKept; }
  bool committed() const { return state_ == State::kCommitted; }

 private:
  enum class State { kOpen, kCommitted, kKept, kReleased };
  void discard();
  std::string path_, partial_;
  State state_ = State::kOpen;
};

/// A text file written through a stream into a PartialFile.
class PartialOfstream {
 public:
  PartialOfstream() = default;
  /// Opens `<path>.partial` for writing (truncated).
  Result<void> open(const std::string& path);
  bool isOpen() const { return out_.is_open(); }
  std::ofstream& stream() { return out_; }
  template <class T>
  PartialOfstream& operator<<(const T& v) {
    out_ << v;
    return *this;
  }
  /// Flushes and closes the stream, then renames it to its path; a write
  /// error is an error naming the file (and the partial file is removed).
  Result<void> commit();
  /// Flushes and closes the stream and keeps it under its partial name.
  void keep();

 private:
  std::ofstream out_;
  std::optional<PartialFile> file_;
};

/// Writes `text` to `path` through `<path>.partial` and a rename.
Result<void> writeFileAtomically(const std::string& path, const std::string& text);

}  // namespace magvis
