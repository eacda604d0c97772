# Seed 003's hexapod laws (P-SM, CF-FF) in float beside double in closed loop against the hexapod
# tests' simulated machine (bounds derived in the file); the float laws heap-free. Labels
# control closedloop, outside the sanitizer pass like hexapod_closed_loop_test (0.2 s in the
# release tree, 3 min under ASan in Debug).
mc_add_gtest(NAME scalar_hexapod_test
  SOURCES hexapod_scalar_test.cpp
  LIBS fw_hexapod_control mc_test_alloc_hooks
  LABELS control closedloop)

# P-SM and CF-FF's update() in double and in float on the Cortex-M targets, the float efforts
# checked against double (firmware/apps/mcu_scalar/hexapod_step_cost.cpp under qemu-system-arm).
mc_add_mcu_test(NAME scalar.hexapod IMAGE mcu_scalar_hexapod PRESETS cortex-m7 cortex-m4f
  PASS "hexapod-step: 0 failures")
