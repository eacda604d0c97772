# Seed 000's contour laws and the joint PD in float beside double: closed loop against the
# contours' true arm, the float and double step on the host (bench) and on the Cortex-M targets.
mc_add_gtest(NAME scalar_side_by_side_test
  SOURCES side_by_side_test.cpp
  LIBS fw_contour_control fw_control mc_test_alloc_hooks mc_test_common
  LABELS unit control)

mc_add_benchmark(NAME bench_scalar SOURCES bench_scalar.cpp
  LIBS fw_contour_control fw_control mc_test_common)

# The cost of each law's update() in double and in float on the Cortex-M targets
# (firmware/apps/mcu_scalar/contour_step_cost.cpp under qemu-system-arm; tools/mcu-run builds
# the cross tree on demand, skips with 77 where the toolchain or qemu is missing).
mc_add_mcu_test(NAME scalar.contour IMAGE mcu_scalar_contour PRESETS cortex-m7 cortex-m4f
  PASS "scalar-step: 0 failures")
