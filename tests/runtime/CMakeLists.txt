# Firmware runtime: cyclic executive against scripted drives on a virtual clock, its building
# blocks, the host record and stats sinks, and the arm2 image.
mc_add_gtest(NAME runtime_tests
  SOURCES executive_test.cpp units_test.cpp record_sink_test.cpp arm2_image_test.cpp
  LIBS fw_runtime fw_app_arm2 hal_linux
  LABELS unit runtime)

# Own binary: it replaces the global allocation functions to count heap use in the cycle.
mc_add_gtest(NAME runtime_noalloc_tests
  SOURCES noalloc_test.cpp
  LIBS fw_runtime fw_control hal_linux
  LABELS unit runtime)

# Costs of the cycle's parts (label bench: prints figures, never fails on a slow machine).
mc_add_benchmark(NAME bench_runtime SOURCES bench_runtime.cpp
  LIBS fw_runtime fw_control hal_linux REPETITIONS 3)

# The Linux entry's options with the arm2 image (check-params, record, stats, realtime priority).
add_test(NAME runtime.firmware_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/firmware_cli_test.sh $<TARGET_FILE:arm2-firmware>
          ${CMAKE_CURRENT_BINARY_DIR}/firmware_cli)
set_tests_properties(runtime.firmware_cli PROPERTIES LABELS "unit;runtime" TIMEOUT 60
                     FAIL_REGULAR_EXPRESSION "FAILED")
mc_add_unit_deps(arm2-firmware)
