#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define WBC_COUNT_MALLOC 0
#else
#define WBC_COUNT_MALLOC 1
#endif

namespace {
std::atomic<std::size_t> g_new{0};
std::atomic<std::size_t> g_malloc{0};
std::atomic<std::size_t> g_eigen{0};
}  // namespace

namespace wbc::test {
AllocationCounts allocationCounts() { return AllocationCounts{g_new.load(), g_malloc.load(), g_eigen.load()}; }
void resetAllocationCounts() {
  g_new = 0;
  g_malloc = 0;
  g_eigen = 0;
}
bool mallocIsCounted() { return WBC_COUNT_MALLOC != 0; }
void onEigenAssert(const char*) { ++g_eigen; }
}  // namespace wbc::test

#if WBC_COUNT_MALLOC
// glibc: "Replacing malloc" — define the family and forward to the __libc_ entry points.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  ++g_malloc;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  ++g_malloc;
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  ++g_malloc;
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  ++g_malloc;
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  ++g_malloc;
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  ++g_malloc;
  *out = __libc_memalign(a, n);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
#endif

// Replaceable allocation functions (all forms route through these two).
void* operator new(std::size_t n) {
  ++g_new;
  if (void* p = std::malloc(n != 0 ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_new;
  return std::malloc(n != 0 ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return ::operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
