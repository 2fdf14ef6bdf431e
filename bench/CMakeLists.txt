# Benchmarks (host only): Google Benchmark, and a fixed-count driver for callgrind.
find_package(benchmark REQUIRED)
add_executable(wbc_bench_dynamics bench_dynamics.cpp)
target_link_libraries(wbc_bench_dynamics PRIVATE wbc_core benchmark::benchmark)
add_executable(wbc_callgrind_dynamics callgrind_dynamics.cpp)
target_link_libraries(wbc_callgrind_dynamics PRIVATE wbc_core)

# ---- BEGIN bench_qp (owner: wrench-distribution QP) ------------------------------------------
# The fixed-size active-set QP on the two-foot contact-wrench problem, cold and warm-started.
add_executable(wbc_bench_qp bench_qp.cpp)
target_link_libraries(wbc_bench_qp PRIVATE wbc_core benchmark::benchmark)
# ---- END bench_qp ------------------------------------------------------------------------------

# ---- BEGIN bench_controller (owner: balancing controller) -----------------------------------
# One full control step, the distribution QP alone, and the tail over 10^6 steps.
add_executable(wbc_bench_controller bench_controller.cpp)
target_link_libraries(wbc_bench_controller PRIVATE wbc_core benchmark::benchmark)
# The same steps, a fixed number of them, for callgrind (scripts/bench-controller.sh).
add_executable(wbc_callgrind_controller callgrind_controller.cpp)
target_link_libraries(wbc_callgrind_controller PRIVATE wbc_core)
# ---- END bench_controller ----------------------------------------------------------------------

# ---- BEGIN bench_drivers (owner: SocketCAN drivers) -------------------------------------------
# Codec, protocol engine and full driver read+write cycle (the latter on vcan: run it through
# scripts/vcan-run.sh). Figures and commands: docs/drivers.md.
if(TARGET wbc_drivers)
  add_executable(wbc_bench_drivers bench_drivers.cpp)
  target_link_libraries(wbc_bench_drivers PRIVATE wbc_drivers benchmark::benchmark)
endif()
# ---- END bench_drivers -------------------------------------------------------------------------
