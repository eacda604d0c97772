# Seed 003 hexapod, firmware side: model (firmware/models/hexapod), desired motions and laws
# (firmware/control/hexapod), the image's parameter table (firmware/apps/hexapod).
mc_add_gtest(NAME hexapod_model_test
  SOURCES model_test.cpp
  LIBS fw_hexapod_control
  LABELS unit hexapod)

mc_add_gtest(NAME hexapod_trajectory_test
  SOURCES trajectory_test.cpp
  LIBS fw_hexapod_control
  LABELS unit hexapod)

# The agreement with the plant's independent inverse dynamics (plant_sim/hexapod_plant).
if(TARGET hexapod_mechanics)
  mc_add_gtest(NAME hexapod_plant_agreement_test
    SOURCES plant_agreement_test.cpp
    LIBS fw_hexapod_control hexapod_mechanics
    LABELS unit hexapod)
endif()

mc_add_gtest(NAME hexapod_law_test
  SOURCES law_test.cpp
  LIBS fw_hexapod_control
  LABELS unit hexapod)

# Closed loops over simulated seconds on a firmware-side hexapod: about 1 s per run in the
# release tree but some 18 s per run under ASan+UBSan, so not in the sanitizer pass (label unit);
# the release pass runs it.
mc_add_gtest(NAME hexapod_closed_loop_test
  SOURCES closed_loop_test.cpp
  LIBS fw_hexapod_control
  LABELS hexapod closedloop
  TIMEOUT 600)

# Separate binary: it replaces the global allocation functions to count heap use.
mc_add_gtest(NAME hexapod_alloc_test
  SOURCES alloc_test.cpp
  LIBS fw_hexapod_control mc_test_alloc_hooks mc_test_common
  LABELS unit hexapod)

# One 2 kHz P-SM step including the trajectory generation (Google Benchmark; figures only).
mc_add_benchmark(NAME bench_hexapod SOURCES bench_hexapod.cpp
  LIBS fw_hexapod_control mc_test_common)

# The identification of p_hat against the plant's inverse dynamics (identification.hpp): prints
# the identified vector and checks the firmware's committed default against it.
if(TARGET hexapod_mechanics)
  mc_add_gtest(NAME hexapod_identification_test
    SOURCES identification_test.cpp
    LIBS fw_hexapod_control hexapod_mechanics
    LABELS unit hexapod)
endif()
