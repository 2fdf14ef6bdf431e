#pragma once
// Counts heap allocations in this process: every replaceable operator new, and (outside
// ASan builds, where the sanitizer owns malloc) malloc/calloc/realloc/memalign through
// glibc's documented replacement hooks. Also records Eigen's runtime no-malloc assertions.
#include <cstddef>

namespace wbc::test {

struct AllocationCounts {
  std::size_t operator_new = 0;
  std::size_t malloc = 0;
  std::size_t eigen_guard_fired = 0;
  std::size_t total() const { return operator_new + malloc; }
};

/// Counts since the last reset.
AllocationCounts allocationCounts();
void resetAllocationCounts();
/// True when malloc itself is counted (false under ASan).
bool mallocIsCounted();

void onEigenAssert(const char* condition);

}  // namespace wbc::test
