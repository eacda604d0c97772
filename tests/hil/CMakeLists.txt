# System tests of the HIL runner (tools/hil) with the real plant process and firmware image of
# this build tree (--no-build --bin). Each test is one case of hil_system_test.py; run folders go
# below the build tree. Label: hil.
set(_hil_test ${CMAKE_CURRENT_SOURCE_DIR}/hil_system_test.py)
set(_bins
  ${PROJECT_BINARY_DIR}/plant_sim/arm2_plant/arm2-plant
  ${PROJECT_BINARY_DIR}/firmware/apps/arm2/arm2-firmware
  ${PROJECT_BINARY_DIR}/tools/canlog/canlog
  ${PROJECT_BINARY_DIR}/tools/candecode/candecode)

# case timeout labels
set(_cases
  "candecode_load 30 hil"
  "run_arm2_track 120 hil"
  "refuse_before_start 60 hil"
  "lockstep_determinism 240 hil"
  "realtime_run 120 hil"
  "kill_plant 120 hil"
  "kill_firmware 120 hil")
foreach(c IN LISTS _cases)
  separate_arguments(c)
  list(GET c 0 _name)
  list(GET c 1 _timeout)
  add_test(NAME hil.${_name}
    COMMAND ${_hil_test} --bin ${PROJECT_BINARY_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/${_name} ${_name})
  set_tests_properties(hil.${_name} PROPERTIES LABELS "hil" TIMEOUT ${_timeout})
  if(NOT _name STREQUAL "candecode_load")
    set_tests_properties(hil.${_name} PROPERTIES REQUIRED_FILES "${_bins}")
  endif()
endforeach()
# Wall-clock runs measure wake-up jitter and depend on the feedback deadline: keep the machine
# otherwise quiet for them.
set_tests_properties(hil.realtime_run hil.kill_plant PROPERTIES RUN_SERIAL TRUE)
# The longest of these (17 s measured): ctest -j starts it early.
set_tests_properties(hil.lockstep_determinism PROPERTIES COST 17)
