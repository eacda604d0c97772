# Seed 004's quaternion and pose tools in float beside double (bounds derived in the file).
mc_add_gtest(NAME scalar_quaternion_test
  SOURCES quaternion_scalar_test.cpp
  LIBS fw_math Eigen3::Eigen
  LABELS unit math)

# The LWR4+ model (seed 004) in float beside double (bounds derived in the file).
mc_add_gtest(NAME scalar_lwr4_test
  SOURCES lwr4_scalar_test.cpp
  LIBS fw_model_lwr4
  LABELS unit math)

# Seed 004's virtual-constraint law (GAC) in float beside double on the cutting task against the
# simulated LWR4+ and hand (bound derived in the file); the float law heap-free. Labels control
# phri closedloop, outside the sanitizer pass like scalar_hexapod_test (0.2 s in the release
# tree, 2 min under ASan in Debug: two 2 s closed-loop runs of the arm at 10 kHz).
mc_add_gtest(NAME scalar_vc_test
  SOURCES vc_scalar_test.cpp
  LIBS fw_virtual_constraint mcu_scalar_bounds mcu_golden_cases mc_test_alloc_hooks
  LABELS control phri closedloop)

# The virtual-constraint step (GAC, cutting task) in double and in float on the Cortex-M targets,
# the float torques checked against the double ones on the same inputs within the bound of
# vc_scalar_test.cpp (firmware/apps/mcu_scalar/vc_step_cost.cpp under
# qemu-system-arm; tools/mcu-run builds the cross tree on demand, skips with 77 where the
# toolchain or qemu is missing).
mc_add_mcu_test(NAME scalar.vc IMAGE mcu_scalar_vc PRESETS cortex-m7 cortex-m4f
  PASS "vc-step: 0 failures")
