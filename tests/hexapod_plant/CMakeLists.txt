# Hexapod plant (plant_sim/hexapod_plant): mechanics unit tests.
mc_add_gtest(NAME hexapod_plant_mechanics_test
  SOURCES mechanics_test.cpp
  LIBS hexapod_mechanics
  LABELS unit plant)

# The hexapod-plant process against a scripted controller (fork/exec, user-space bus).
mc_add_gtest(NAME hexapod_plant_process_test
  SOURCES plant_process_test.cpp
  LIBS hal_linux fw_protocol
  LABELS unit plant
  TIMEOUT 120)
add_dependencies(hexapod_plant_process_test hexapod-plant)
target_compile_definitions(hexapod_plant_process_test PRIVATE
  HEXAPOD_PLANT_BIN="$<TARGET_FILE:hexapod-plant>")

