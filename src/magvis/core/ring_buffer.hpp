#pragma once
// RingBuffer<T>: a fixed-capacity double-ended sequence with insertion, whose
// storage is allocated once, at construction (the real-time path allocates
// nothing per sample, ARCHITECTURE.md §4). Elements are assigned into
// existing slots, never constructed or destroyed after construction, so a T
// that holds no heap memory (or keeps its capacity on assignment) costs no
// allocation per operation.
#include <cstddef>
#include <vector>

#include "magvis/core/assert.hpp"

namespace magvis {

template <class T>
class RingBuffer {
 public:
  /// `capacity` slots, each a copy of `prototype`.
  RingBuffer(std::size_t capacity, const T& prototype) : buf_(capacity, prototype) {
    MAGVIS_ASSERT(capacity > 0, "RingBuffer needs a capacity");
  }

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return buf_.size(); }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == buf_.size(); }

  /// Element i counted from the front (0 = oldest).
  T& operator[](std::size_t i) { return buf_[slot(i)]; }
  const T& operator[](std::size_t i) const { return buf_[slot(i)]; }
  T& front() { return (*this)[0]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size_ - 1]; }

  /// Appends a copy of v; the buffer must not be full.
  T& pushBack(const T& v) {
    MAGVIS_ASSERT(!full(), "RingBuffer::pushBack on a full buffer");
    ++size_;
    back() = v;
    return back();
  }
  /// Inserts a copy of v before element pos (pos = size() appends), moving the
  /// later elements back by one; the buffer must not be full.
  T& insert(std::size_t pos, const T& v) {
    MAGVIS_ASSERT(!full() && pos <= size_, "RingBuffer::insert out of range or on a full buffer");
    ++size_;
    for (std::size_t i = size_ - 1; i > pos; --i) (*this)[i] = (*this)[i - 1];
    (*this)[pos] = v;
    return (*this)[pos];
  }
  void popFront() {
    MAGVIS_ASSERT(size_ > 0, "RingBuffer::popFront on an empty buffer");
    head_ = (head_ + 1) % buf_.size();
    --size_;
  }
  void clear() { size_ = 0; }

 private:
  std::size_t slot(std::size_t i) const { return (head_ + i) % buf_.size(); }
  std::vector<T> buf_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace magvis
