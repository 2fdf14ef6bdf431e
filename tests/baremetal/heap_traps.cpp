// Heap and exception traps of the bare-metal images.
//
// The controller core must never allocate. On the target this is enforced twice:
//   * at link time: every allocation entry point of newlib is redirected with
//     -Wl,--wrap=SYMBOL (see tests/baremetal/CMakeLists.txt) to the __wrap_SYMBOL below, and
//     operator new/delete (every variant) are replaced here, so no real allocator is ever
//     linked; scripts/check-baremetal-symbols.sh fails the build if one is;
//   * at run time: each of those entry points prints "HEAP TRAP: <what>" through semihosting
//     and ends the run with BM_EXIT_HEAP_TRAP. A reference that only exists in code that is
//     never executed (Eigen's dynamic-size GEMM blocking and LLT temporaries) costs nothing;
//     executing it fails the test. wbc_baremetal_trap_selftest proves each trap fires.
//
// free(NULL) and delete nullptr are trapped too: no allocation ever succeeded, so any call
// into the deallocation side means a dynamic-size object exists somewhere.
#include <cstddef>
#include <new>

#include "bm_runtime.h"

namespace {

[[noreturn]] void heap_trap(const char* what, std::size_t bytes) {
  bm_puts("HEAP TRAP: ");
  bm_puts(what);
  bm_puts(" (");
  bm_put_u32(static_cast<uint32_t>(bytes));
  bm_puts(" bytes) -- the bare-metal image must not allocate\n");
  bm_exit(BM_EXIT_HEAP_TRAP);
}

}  // namespace

struct _reent;  // newlib's reentrancy structure; only passed through

extern "C" {

// ---- newlib allocator entry points, reached through -Wl,--wrap=... ----------------------
void* __wrap_malloc(std::size_t n) { heap_trap("malloc", n); }
void* __wrap_calloc(std::size_t count, std::size_t n) { heap_trap("calloc", count * n); }
void* __wrap_realloc(void*, std::size_t n) { heap_trap("realloc", n); }
void __wrap_free(void*) { heap_trap("free", 0); }
void* __wrap_memalign(std::size_t, std::size_t n) { heap_trap("memalign", n); }
void* __wrap_aligned_alloc(std::size_t, std::size_t n) { heap_trap("aligned_alloc", n); }
int __wrap_posix_memalign(void**, std::size_t, std::size_t n) { heap_trap("posix_memalign", n); }
void* __wrap_valloc(std::size_t n) { heap_trap("valloc", n); }
void* __wrap_pvalloc(std::size_t n) { heap_trap("pvalloc", n); }
void* __wrap__malloc_r(_reent*, std::size_t n) { heap_trap("_malloc_r", n); }
void* __wrap__calloc_r(_reent*, std::size_t count, std::size_t n) {
  heap_trap("_calloc_r", count * n);
}
void* __wrap__realloc_r(_reent*, void*, std::size_t n) { heap_trap("_realloc_r", n); }
void __wrap__free_r(_reent*, void*) { heap_trap("_free_r", 0); }
void* __wrap__memalign_r(_reent*, std::size_t, std::size_t n) { heap_trap("_memalign_r", n); }
void* __wrap__sbrk(std::ptrdiff_t n) { heap_trap("_sbrk", static_cast<std::size_t>(n)); }
void* __wrap__sbrk_r(_reent*, std::ptrdiff_t n) {
  heap_trap("_sbrk_r", static_cast<std::size_t>(n));
}

// ---- C++ runtime hooks ------------------------------------------------------------------
void __cxa_pure_virtual() { bm_fail("PURE VIRTUAL CALL\n", BM_EXIT_PURE_VIRTUAL); }
void __cxa_deleted_virtual() { bm_fail("DELETED VIRTUAL CALL\n", BM_EXIT_PURE_VIRTUAL); }

// Static destructors never run (the image never exits through libc), so registering one is a
// no-op. Replacing these keeps newlib's atexit tables, which can allocate, out of the image.
void* __dso_handle = nullptr;
int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }
int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }

// newlib's abort() raises SIGABRT through _kill and its __assert_func prints with fiprintf
// (which allocates): both are replaced.
[[noreturn]] void abort() { bm_fail("ABORT\n", BM_EXIT_ABORT); }
[[noreturn]] void __assert_func(const char* file, int line, const char* func, const char* expr) {
  bm_puts("ASSERT FAILED: ");
  bm_puts(expr != nullptr ? expr : "?");
  bm_puts(" at ");
  bm_puts(file != nullptr ? file : "?");
  bm_puts(":");
  bm_put_i32(line);
  if (func != nullptr) {
    bm_puts(" in ");
    bm_puts(func);
  }
  bm_puts("\n");
  bm_exit(BM_EXIT_ASSERT);
}

}  // extern "C"

// ---- operator new / delete: every replaceable variant ------------------------------------
void* operator new(std::size_t n) { heap_trap("operator new", n); }
void* operator new[](std::size_t n) { heap_trap("operator new[]", n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  heap_trap("operator new(nothrow)", n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  heap_trap("operator new[](nothrow)", n);
}
void* operator new(std::size_t n, std::align_val_t) { heap_trap("operator new(align)", n); }
void* operator new[](std::size_t n, std::align_val_t) { heap_trap("operator new[](align)", n); }
void* operator new(std::size_t n, std::align_val_t, const std::nothrow_t&) noexcept {
  heap_trap("operator new(align, nothrow)", n);
}
void* operator new[](std::size_t n, std::align_val_t, const std::nothrow_t&) noexcept {
  heap_trap("operator new[](align, nothrow)", n);
}

void operator delete(void*) noexcept { heap_trap("operator delete", 0); }
void operator delete[](void*) noexcept { heap_trap("operator delete[]", 0); }
void operator delete(void*, std::size_t n) noexcept { heap_trap("operator delete(sized)", n); }
void operator delete[](void*, std::size_t n) noexcept { heap_trap("operator delete[](sized)", n); }
void operator delete(void*, const std::nothrow_t&) noexcept {
  heap_trap("operator delete(nothrow)", 0);
}
void operator delete[](void*, const std::nothrow_t&) noexcept {
  heap_trap("operator delete[](nothrow)", 0);
}
void operator delete(void*, std::align_val_t) noexcept { heap_trap("operator delete(align)", 0); }
void operator delete[](void*, std::align_val_t) noexcept {
  heap_trap("operator delete[](align)", 0);
}
void operator delete(void*, std::size_t n, std::align_val_t) noexcept {
  heap_trap("operator delete(sized, align)", n);
}
void operator delete[](void*, std::size_t n, std::align_val_t) noexcept {
  heap_trap("operator delete[](sized, align)", n);
}
void operator delete(void*, std::align_val_t, const std::nothrow_t&) noexcept {
  heap_trap("operator delete(align, nothrow)", 0);
}
void operator delete[](void*, std::align_val_t, const std::nothrow_t&) noexcept {
  heap_trap("operator delete[](align, nothrow)", 0);
}
