# Hexapod plant (plant_sim/hexapod_plant): mechanics unit tests.
mc_add_gtest(NAME hexapod_plant_mechanics_test
  SOURCES mechanics_test.cpp
  LIBS hexapod_mechanics
  LABELS unit plant)
set_property(DIRECTORY APPEND PROPERTY LABELS unit plant)
