// A deliberately broken bare-metal image, never run: it links the real newlib allocator
// (through __real_malloc, which --wrap leaves pointing at the original) and the C++ throw
// machinery. The ctest baremetal_symbol_check_rejects_heap_and_exceptions runs
// scripts/check-baremetal-symbols.sh on it and expects the check to fail.
#include <cstddef>

extern "C" void* __real_malloc(std::size_t);

namespace {
volatile std::size_t g_bytes = 16;
void* volatile g_sink = nullptr;

[[noreturn]] void throw_it(int v) { throw v; }
}  // namespace

int main() {
  g_sink = __real_malloc(g_bytes);
  if (g_sink == nullptr) throw_it(1);
  return 0;
}
