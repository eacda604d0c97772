# System tests of seed 002's contact scenarios (tools/hil with arm2-plant and
# arm2-impedance-firmware of this build tree): one test per task, each 3 force levels x 3
# controllers of 3 s of RUN. Labels hil;impedance (release tree only: the runs take some 30 s
# of wall time each test on the 2-core CI machine).
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  set(_imp_test ${CMAKE_CURRENT_SOURCE_DIR}/hil_impedance_test.py)
  set(_imp_bins
    ${PROJECT_BINARY_DIR}/plant_sim/arm2_plant/arm2-plant
    ${PROJECT_BINARY_DIR}/firmware/apps/arm2_impedance/arm2-impedance-firmware
    ${PROJECT_BINARY_DIR}/tools/canlog/canlog
    ${PROJECT_BINARY_DIR}/tools/candecode/candecode)
  foreach(task circle triangle sine)
    add_test(NAME hil.impedance.${task}
      COMMAND ${_imp_test} --bin ${PROJECT_BINARY_DIR}
              --work ${CMAKE_CURRENT_BINARY_DIR}/${task} ${task})
    # COST: about 10 s each (measured): started early by ctest -j
    set_tests_properties(hil.impedance.${task} PROPERTIES LABELS "hil;impedance" TIMEOUT 240 COST 10
                         REQUIRED_FILES "${_imp_bins}")
  endforeach()
endif()
