# Timing and determinism: the cycle's system calls (seccomp, unit), the host timing report and
# the lockstep determinism runs (release tree, tools/hil).
mc_add_gtest(NAME cycle_syscall_test
  SOURCES syscall_test.cpp
  LIBS fw_runtime fw_control hal_linux
  LABELS unit runtime)

# Lockstep determinism under load (a busy process per core) and with the user-space bus's
# timing model on and off (tools/hil runs of this tree's binaries; label hil: release tree).
set(_hil_bins
  ${PROJECT_BINARY_DIR}/plant_sim/arm2_plant/arm2-plant
  ${PROJECT_BINARY_DIR}/firmware/apps/arm2/arm2-firmware
  ${PROJECT_BINARY_DIR}/tools/canlog/canlog
  ${PROJECT_BINARY_DIR}/tools/candecode/candecode)
foreach(c loaded timing)
  add_test(NAME timing.determinism_${c}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/determinism_test.py --bin ${PROJECT_BINARY_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/determinism_${c} ${c})
  set_tests_properties(timing.determinism_${c} PROPERTIES LABELS "hil;timing" TIMEOUT 400
    REQUIRED_FILES "${_hil_bins}")
endforeach()
# the loaded case keeps every core busy on purpose
set_tests_properties(timing.determinism_loaded PROPERTIES RUN_SERIAL TRUE)

# tools/cycle-report runs (1 s real-time runs of two scenarios) and its figures are consistent.
add_test(NAME timing.cycle_report
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cycle_report_test.py --bin ${PROJECT_BINARY_DIR}
          --work ${CMAKE_CURRENT_BINARY_DIR}/cycle_report)
set_tests_properties(timing.cycle_report PROPERTIES LABELS "timing" TIMEOUT 300 RUN_SERIAL TRUE
  REQUIRED_FILES "${_hil_bins}")

# The same seccomp window around every image with every law (the images as app_main builds them),
# one executable per image (each image library defines app_main).
set(_images fw_app_arm2 fw_app_arm2_impedance fw_app_hexapod fw_app_lwr)
foreach(i RANGE 3)
  list(GET _images ${i} _lib)
  mc_add_gtest(NAME image_syscall_test_${i}
    SOURCES image_syscall_test.cpp
    LIBS ${_lib} hal_linux
    LABELS unit runtime)
  target_compile_definitions(image_syscall_test_${i} PRIVATE MC_IMAGE=${i})
endforeach()
