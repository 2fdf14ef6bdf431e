// A fixed number of foot-QP solves, for instructions per solve with valgrind --tool=callgrind
// (scripts/bench-qp.sh: the difference of two counts divided by the difference of the solve
// counts, so that the set-up cancels). Instances of qp_problems.hpp (also bench_qp.cpp's):
//   sat-cold / sat-warm   the demanding pair (9 rows active), from scratch / warm-started
//   seq-cold / seq-warm   the walking-like sequence of 512 ticks
// Usage: wbc_callgrind_qp sat-cold|sat-warm|seq-cold|seq-warm SOLVES
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "qp_problems.hpp"

int main(int argc, char** argv) {
  const char* modes[] = {"sat-cold", "sat-warm", "seq-cold", "seq-warm"};
  int mode = -1;
  for (int k = 0; argc == 3 && k < 4; ++k)
    if (std::strcmp(argv[1], modes[k]) == 0) mode = k;
  char* end = nullptr;
  const long solves = argc == 3 ? std::strtol(argv[2], &end, 10) : -1;
  if (mode < 0 || end == argv[2] || *end != '\0' || solves < 0 || solves > 10000000) {
    std::fprintf(stderr, "usage: wbc_callgrind_qp sat-cold|sat-warm|seq-cold|seq-warm SOLVES\n");
    return 2;
  }
  const auto& problems = mode < 2 ? bench_qp::saturatedPair() : bench_qp::sequence();
  const bool warm = (mode % 2) == 1;
  static bench_qp::Qp qp;
  static bench_qp::Qp::Result r;
  long iterations = 0, failures = 0;
  for (long k = 0; k < solves; ++k) {
    const auto st = qp.solve(problems[static_cast<std::size_t>(k) % problems.size()], r, warm);
    iterations += r.iterations;
    failures += wbc::qp::hasSolution(st) ? 0 : 1;
  }
  std::printf("%s: %ld solves, %.2f iterations per solve, x[2] %.6f\n", argv[1], solves,
              solves > 0 ? static_cast<double>(iterations) / static_cast<double>(solves) : 0.0, r.x[2]);
  return failures == 0 ? 0 : 1;
}
