# Seed 002's impedance laws (impedance-es, impedance-fixed, torque-impedance) in float beside
# double against the impedance tests' simulated arm and contact: the float law fed the double
# run's inputs within a derived bound, and both in closed loop (tracking and force RMS); the float
# laws heap-free (bounds derived in the file; 0.3 s in the release tree).
mc_add_gtest(NAME scalar_impedance_test
  SOURCES impedance_scalar_test.cpp
  LIBS fw_impedance plant_mechanics mc_test_alloc_hooks
  LABELS unit impedance)
