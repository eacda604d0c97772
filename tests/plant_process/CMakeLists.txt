# The plant processes against a scripted controller in the test (fork/exec, user-space bus;
# plant_harness.hpp, also used by tests/hexapod_plant/plant_process_test.cpp).
# What every plant process does, parametrised over arm2-plant, lwr-plant and hexapod-plant:
mc_add_gtest(NAME plant_processes_test
  SOURCES test_plant_processes.cpp
  LIBS hal_linux fw_protocol
  LABELS unit plant
  TIMEOUT 240)
add_dependencies(plant_processes_test arm2-plant lwr-plant hexapod-plant)
target_compile_definitions(plant_processes_test PRIVATE
  ARM2_PLANT_BIN="$<TARGET_FILE:arm2-plant>" LWR_PLANT_BIN="$<TARGET_FILE:lwr-plant>"
  HEXAPOD_PLANT_BIN="$<TARGET_FILE:hexapod-plant>")
# What only arm2-plant does:
mc_add_gtest(NAME test_arm2_plant_process
  SOURCES test_arm2_plant.cpp
  LIBS hal_linux fw_protocol
  LABELS unit plant
  TIMEOUT 120)
add_dependencies(test_arm2_plant_process arm2-plant)
target_compile_definitions(test_arm2_plant_process PRIVATE
  ARM2_PLANT_BIN="$<TARGET_FILE:arm2-plant>")
