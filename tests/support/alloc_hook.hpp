#pragma once
// Counts C++ heap allocations in a test executable, to show code allocates
// nothing per sample. Include from exactly ONE source file of a test binary:
// it replaces the global operator new/delete (the whole unaligned family, so
// that every pointer is freed by the allocator that made it — AddressSanitizer
// checks this). Eigen allocates with malloc, not new: a binary that must see
// those too links with -Wl,--wrap=malloc and includes alloc_hook_malloc.hpp
// instead, which counts malloc into magvis::test::g_allocations as well.
#include <cstddef>
#include <cstdlib>
#include <new>

namespace magvis::test {
inline std::size_t g_allocations = 0;  ///< operator new calls so far
}  // namespace magvis::test

// GCC cannot see that the replaced new and delete pair malloc with free.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++magvis::test::g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++magvis::test::g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
