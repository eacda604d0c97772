# Seed 003's hexapod laws (P-SM, CF-FF) in float beside double in closed loop against the hexapod
# tests' simulated machine (bounds derived in the file); the float laws heap-free. Labels
# control closedloop, outside the sanitizer pass like hexapod_closed_loop_test (0.2 s in the
# release tree, 3 min under ASan in Debug).
mc_add_gtest(NAME scalar_hexapod_test
  SOURCES hexapod_scalar_test.cpp
  LIBS fw_hexapod_control mc_test_alloc_hooks
  LABELS control closedloop)
