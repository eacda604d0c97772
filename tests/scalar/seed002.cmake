# Seed 002's impedance laws (impedance-es, impedance-fixed, torque-impedance) in float beside
# double against the impedance tests' simulated arm and contact: the float law fed the double
# run's inputs within a derived bound, and both in closed loop (tracking and force RMS); the float
# laws heap-free (bounds derived in the file; 0.3 s in the release tree).
mc_add_gtest(NAME scalar_impedance_test
  SOURCES impedance_scalar_test.cpp
  LIBS fw_impedance plant_mechanics mc_test_alloc_hooks
  LABELS unit impedance)

# One update() of each law in double and in float on the host (Google Benchmark, label bench).
mc_add_benchmark(NAME bench_scalar_impedance SOURCES impedance_bench_scalar.cpp
  LIBS fw_impedance)

# The three laws' step in double and in float on the Cortex-M targets, the float efforts checked
# against double (firmware/apps/mcu_scalar/impedance_step_cost.cpp under qemu-system-arm).
mc_add_mcu_test(NAME scalar.impedance IMAGE mcu_scalar_impedance PRESETS cortex-m7 cortex-m4f
  PASS "impedance-step: 0 failures")
