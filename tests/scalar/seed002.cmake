# Seed 002's impedance laws (impedance-es, impedance-fixed, torque-impedance) in float beside
# double against the impedance tests' simulated arm and contact: the float law fed the double
# run's inputs within a derived bound, and both in closed loop (tracking and force RMS); the float
# laws heap-free (bounds derived in the file; 0.3 s in the release tree).
mc_add_gtest(NAME scalar_impedance_test
  SOURCES impedance_scalar_test.cpp
  LIBS fw_impedance plant_mechanics mc_test_alloc_hooks
  LABELS unit impedance)

# One update() of each law in double and in float on the host (Google Benchmark, label bench).
find_package(benchmark REQUIRED)
add_executable(bench_scalar_impedance impedance_bench_scalar.cpp)
target_link_libraries(bench_scalar_impedance PRIVATE fw_impedance benchmark::benchmark mc_warnings)
add_test(NAME bench.scalar_impedance
  COMMAND bench_scalar_impedance --benchmark_min_time=0.05 --benchmark_repetitions=5
          --benchmark_report_aggregates_only=true
          --benchmark_out=${CMAKE_CURRENT_BINARY_DIR}/bench_scalar_impedance.json
          --benchmark_out_format=json)
set_tests_properties(bench.scalar_impedance PROPERTIES LABELS bench TIMEOUT 300)

# The three laws' step in double and in float on the Cortex-M targets, the float efforts checked
# against double (firmware/control/impedance/mcu/impedance_step_cost.cpp under qemu-system-arm).
foreach(preset cortex-m7 cortex-m4f)
  add_test(NAME mcu.${preset}.impedance_step_cost
    COMMAND ${PROJECT_SOURCE_DIR}/tools/mcu-run ${preset} impedance_step_cost)
  set_tests_properties(mcu.${preset}.impedance_step_cost PROPERTIES LABELS "mcu"
    SKIP_RETURN_CODE 77 TIMEOUT 600 PASS_REGULAR_EXPRESSION "impedance-step: 0 failures.*exit status 0")
endforeach()
