# Benchmarks (label bench): they print their figures and never fail on a slow or noisy machine.

# One-way frame latency of the user-space CAN bus between two processes.
add_executable(simbus_latency simbus_latency.cpp)
target_link_libraries(simbus_latency PRIVATE hal_linux mc_warnings)
add_test(NAME bench.simbus_latency
  COMMAND simbus_latency --frames 20000 --json ${CMAKE_CURRENT_BINARY_DIR}/simbus_latency.json)
set_tests_properties(bench.simbus_latency PROPERTIES LABELS bench TIMEOUT 300)

# Protocol layer costs per cycle (Google Benchmark; JSON next to the binary).
mc_add_benchmark(NAME bench_protocol SOURCES bench_protocol.cpp
  LIBS fw_protocol)
