// Proves that the heap traps fire: every case below takes one allocation path and must end
// the run with "HEAP TRAP" and a non-zero status (ctest: baremetal_trap_<case>). The case is
// chosen on the semihosting command line (run-mps2-an500.sh IMAGE CASE). "none" takes no
// allocation path and must exit 0, so a trap test cannot pass by always failing. "fault" and
// "stack_overflow" check the runtime's fault reporter and stack guard.
#include <Eigen/Core>
#include <cstdlib>
#include <cstring>
#include <new>

#include "bm_runtime.h"

struct _reent;
extern "C" {
void* _malloc_r(_reent*, std::size_t);
char* strdup(const char*);  // POSIX; not declared by newlib's <string.h> in strict C++17
extern _reent* _impure_ptr;
}

namespace {

volatile std::size_t g_bytes = 64;  // volatile: the compiler cannot fold an allocation away
void* volatile g_sink = nullptr;

bool eq(const char* a, const char* b) { return std::strcmp(a, b) == 0; }

// Recurses with 1 KiB frames: depth 96 needs more than the 64 KiB stack.
int deep(int depth) {
  volatile char frame[1024];
  frame[0] = static_cast<char>(depth);
  frame[sizeof frame - 1] = 0;
  return depth <= 0 ? frame[0] : deep(depth - 1) + frame[sizeof frame - 1];
}

struct Base {
  virtual ~Base() = default;
  virtual int f() const = 0;
};
struct Derived final : Base {
  int f() const override { return 1; }
};

}  // namespace

int main() {
  char arg[64];
  (void)bm_cmdline_args(arg, sizeof arg);
  bm_puts("wbc_baremetal_trap_selftest: case '");
  bm_puts(arg);
  bm_puts("'\n");

  if (eq(arg, "none")) {
    bm_puts("no allocation path taken\n");
    return 0;
  }
  // Not heap traps: the runtime's other guards, tested the same way (must exit non-zero).
  if (eq(arg, "fault")) {  // an undefined instruction: UsageFault, escalated to HardFault
    __asm__ volatile("udf #0");
    return 0;
  }
  if (eq(arg, "stack_overflow")) {
    const int r = deep(96);
    bm_puts("recursion returned\n");
    return r == 0 ? 0 : 1;
  }
  if (eq(arg, "malloc")) {
    g_sink = std::malloc(g_bytes);
  } else if (eq(arg, "calloc")) {
    g_sink = std::calloc(g_bytes, 8);
  } else if (eq(arg, "realloc")) {
    g_sink = std::realloc(g_sink, g_bytes);
  } else if (eq(arg, "free")) {
    std::free(g_sink);
  } else if (eq(arg, "malloc_r")) {  // newlib's reentrant entry point, called directly
    g_sink = _malloc_r(_impure_ptr, g_bytes);
  } else if (eq(arg, "strdup")) {  // an allocation inside newlib itself (strdup -> _malloc_r)
    g_sink = strdup(arg);
  } else if (eq(arg, "new")) {
    g_sink = new Derived();
  } else if (eq(arg, "new_array")) {
    g_sink = new double[g_bytes];
  } else if (eq(arg, "new_nothrow")) {
    g_sink = new (std::nothrow) double[g_bytes];
  } else if (eq(arg, "new_aligned")) {
    struct alignas(64) Wide {
      double v[8];
    };
    g_sink = new Wide();
  } else if (eq(arg, "delete")) {  // the deallocation side traps as well (even for nullptr)
    ::operator delete(g_sink);
  } else if (eq(arg, "eigen_dynamic")) {  // a dynamic-size Eigen object allocates
    Eigen::MatrixXd m(static_cast<Eigen::Index>(g_bytes), 4);
    m.setZero();
    g_sink = m.data();
  } else {
    bm_puts("unknown case (none fault stack_overflow malloc calloc realloc free malloc_r strdup new new_array "
            "new_nothrow new_aligned delete eigen_dynamic)\n");
    return 2;
  }
  bm_puts("FAIL: the allocation returned instead of trapping\n");
  return 1;
}
