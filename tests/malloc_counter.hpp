// Counts heap allocations: malloc itself is interposed (Eigen allocates through malloc, operator new
// does too). Include in exactly one translation unit of a test executable (the interposition is
// global). Set g_counting around the code under test and read g_allocations.
#pragma once

#include <Eigen/Core>  // before the definitions: its <mm_malloc.h> redeclares posix_memalign
#include <atomic>
#include <cstdlib>

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
extern "C" void* __libc_memalign(size_t, size_t);

inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};

extern "C" void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t n, size_t s) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_realloc(p, n);
}
extern "C" void* memalign(size_t a, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_memalign(a, n);
}
extern "C" int posix_memalign(void** p, size_t a, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  *p = __libc_memalign(a, n);
  return *p ? 0 : 12;
}
extern "C" void* aligned_alloc(size_t a, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_memalign(a, n);
}
