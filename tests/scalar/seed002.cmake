# Seed 002's impedance laws (impedance-es, impedance-fixed, torque-impedance) in float beside
# double against the impedance tests' simulated arm and contact: the float law fed the double
# run's inputs within a derived bound, and both in closed loop (tracking and force RMS); the float
# laws heap-free (bounds derived in the file; 0.3 s in the release tree).
mc_add_gtest(NAME scalar_impedance_test
  SOURCES impedance_scalar_test.cpp
  LIBS fw_impedance plant_mechanics mc_test_alloc_hooks
  LABELS unit impedance)

# The three laws' step in double and in float on the Cortex-M targets, the float efforts checked
# against double (firmware/control/impedance/mcu/impedance_step_cost.cpp under qemu-system-arm).
foreach(preset cortex-m7 cortex-m4f)
  add_test(NAME mcu.${preset}.impedance_step_cost
    COMMAND ${PROJECT_SOURCE_DIR}/tools/mcu-run ${preset} impedance_step_cost)
  set_tests_properties(mcu.${preset}.impedance_step_cost PROPERTIES LABELS "mcu"
    SKIP_RETURN_CODE 77 TIMEOUT 600 PASS_REGULAR_EXPRESSION "impedance-step: 0 failures.*exit status 0")
endforeach()
