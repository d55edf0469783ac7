#include "magvis/core/partial_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

namespace magvis {

PartialFile::PartialFile(std::string path) : path_(std::move(path)), partial_(path_ + kSuffix) {
  std::remove(partial_.c_str());
}

PartialFile::PartialFile(PartialFile&& o) noexcept
    : path_(std::move(o.path_)), partial_(std::move(o.partial_)), state_(o.state_) {
  o.state_ = State::kReleased;
}

PartialFile& PartialFile::operator=(PartialFile&& o) noexcept {
  if (this != &o) {
    discard();
    path_ = std::move(o.path_);
    partial_ = std::move(o.partial_);
    state_ = o.state_;
    o.state_ = State::kReleased;
  }
  return *this;
}

PartialFile::~PartialFile() { discard(); }

void PartialFile::discard() {
  if (state_ == State::kOpen) std::remove(partial_.c_str());
  state_ = State::kReleased;
}

Result<void> PartialFile::commit() {
  if (state_ == State::kCommitted) return {};
  if (state_ == State::kReleased) return Error{path_ + ": nothing to commit"};
  if (std::rename(partial_.c_str(), path_.c_str()) != 0)
    return Error{path_ + ": cannot rename " + partial_ + " to it: " + std::strerror(errno)};
  state_ = State::kCommitted;
  return {};
}

Result<void> PartialOfstream::open(const std::string& path) {
  file_.emplace(path);
  out_.open(file_->partialPath());
  if (!out_)
    return Error{path + ": cannot open for writing (" + file_->partialPath() + ": " + std::strerror(errno) + ")"};
  return {};
}

Result<void> PartialOfstream::commit() {
  if (!file_) return Error{"a partial stream committed before it was opened"};
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || !out_) {
    const std::string path = file_->path();
    file_.reset();  // removes the partial file
    return Error{path + ": write failed"};
  }
  return file_->commit();
}

void PartialOfstream::keep() {
  if (!file_) return;
  out_.flush();
  out_.close();
  file_->keep();
}

Result<void> writeFileAtomically(const std::string& path, const std::string& text) {
  PartialOfstream f;
  if (auto r = f.open(path); !r) return r;
  f.stream().write(text.data(), static_cast<std::streamsize>(text.size()));
  return f.commit();
}

}  // namespace magvis
