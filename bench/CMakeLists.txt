# Benchmarks (host only): Google Benchmark, and a fixed-count driver for callgrind.
find_package(benchmark REQUIRED)
add_executable(wbc_bench_dynamics bench_dynamics.cpp)
target_link_libraries(wbc_bench_dynamics PRIVATE wbc_core benchmark::benchmark)
add_executable(wbc_callgrind_dynamics callgrind_dynamics.cpp)
target_link_libraries(wbc_callgrind_dynamics PRIVATE wbc_core)
