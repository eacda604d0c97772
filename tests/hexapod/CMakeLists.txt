# Seed 003 hexapod, firmware side: model (firmware/models/hexapod), desired motions and laws
# (firmware/control/hexapod), the image's parameter table (firmware/apps/hexapod).
mc_add_gtest(NAME hexapod_model_test
  SOURCES model_test.cpp
  LIBS fw_hexapod_model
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

mc_add_gtest(NAME hexapod_closed_loop_test
  SOURCES closed_loop_test.cpp
  LIBS fw_hexapod_control
  LABELS unit hexapod
  TIMEOUT 600)
