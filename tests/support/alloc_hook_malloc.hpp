#pragma once
// support/alloc_hook.hpp, and malloc counted too: Eigen allocates with malloc,
// so a binary that must see those links with -Wl,--wrap=malloc and includes
// this header (instead of alloc_hook.hpp) from exactly one source file.
#include "support/alloc_hook.hpp"

extern "C" void* __real_malloc(std::size_t n);
extern "C" void* __wrap_malloc(std::size_t n) {
  ++magvis::test::g_allocations;
  return __real_malloc(n);
}
