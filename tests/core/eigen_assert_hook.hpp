#pragma once
// Forced into every TU of the no-allocation test (-include): Eigen's assertions, among them
// the EIGEN_RUNTIME_NO_MALLOC guard, are recorded instead of aborting, so a test can show
// both that the guard fires and that the real-time path never trips it.
namespace wbc::test {
void onEigenAssert(const char* condition);
}
#define eigen_assert(x) \
  do {                  \
    if (!(x)) ::wbc::test::onEigenAssert(#x); \
  } while (false)
