#pragma once
// Counts heap allocations so a test can assert that a hot path makes none once its scratch has
// grown: replaces the global operator new and delete. Include it in exactly one source file of
// a test binary (a second would define them twice). GCC 12 flags the malloc/free pairing of a
// replaced operator new as mismatched when it inlines both.
#include <atomic>
#include <cstdlib>
#include <new>

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

/// Allocations since the program started.
inline std::atomic<long> g_allocations{0};

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {  // e.g. std::stable_sort's
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
