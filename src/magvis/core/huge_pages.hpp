#pragma once
// Transparent huge pages for large, short-lived buffers that are filled
// whole (a map grid, an FFT buffer). On Linux with THP in "madvise" mode (the
// Debian default) memory gets 2 MiB pages only when asked for: one page fault
// and one TLB entry per 2 MiB instead of 512, which matters for a strided FFT
// and, on virtual machines, for the cost of first touching the memory. The
// advice is only a hint: it may be ignored, and nothing changes on other
// systems.
#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace magvis::core {

constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;

/// Asks for huge pages over the whole 2 MiB pages inside [p, p + bytes); best
/// effort, before the memory is first written. Does nothing for smaller spans.
inline void adviseHugePages(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHugePageBytes - 1);
  if (last > first) (void)madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace magvis::core
