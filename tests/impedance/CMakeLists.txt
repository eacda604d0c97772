# Seed 002: CPG, extremum seeking, disturbance observer and the impedance laws
# (firmware/control/impedance). The closed loops use the plant's mechanics (plant_sim/mechanics)
# as the true arm.
mc_add_gtest(NAME impedance_core_test
  SOURCES cpg_test.cpp es_test.cpp observer_test.cpp law_test.cpp
  LIBS fw_impedance plant_mechanics
  LABELS unit impedance)

# Separate binary: it replaces the global allocation functions to count heap use.
mc_add_gtest(NAME impedance_alloc_test
  SOURCES alloc_test.cpp
  LIBS fw_impedance mc_test_alloc_hooks mc_test_common
  LABELS unit impedance)

# One control step of each law (Google Benchmark; figures only, never fails on a slow machine).
mc_add_benchmark(NAME bench_impedance SOURCES bench_impedance.cpp
  LIBS fw_impedance)

# The plant's surfaces against the firmware's task paths, and the force-sensor frame.
mc_add_gtest(NAME impedance_contact_test
  SOURCES contact_test.cpp
  LIBS fw_impedance fw_protocol hal_interface
  LABELS unit impedance)
target_include_directories(impedance_contact_test PRIVATE
  ${PROJECT_SOURCE_DIR}/plant_sim/arm2_plant ${PROJECT_SOURCE_DIR}/firmware/apps/arm2_impedance)
