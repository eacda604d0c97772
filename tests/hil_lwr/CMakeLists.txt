# System tests of seed 004 on the LWR4+ (tools/hil runs of lwr-cutting and lwr-folding with the
# lwr-plant process and the lwr-firmware image of this build tree). Labels hil and phri; release
# tree only (the runs are long under the sanitizers). Three cases, about 1 minute each on the
# 2-core CI machine; they can run in parallel.
if(NOT MC_SANITIZE)
  set(_lwr_test ${CMAKE_CURRENT_SOURCE_DIR}/hil_lwr_test.py)
  set(_lwr_bins
    ${PROJECT_BINARY_DIR}/plant_sim/lwr_plant/lwr-plant
    ${PROJECT_BINARY_DIR}/firmware/apps/lwr/lwr-firmware
    ${PROJECT_BINARY_DIR}/tools/canlog/canlog
    ${PROJECT_BINARY_DIR}/tools/candecode/candecode)
  foreach(_case cutting folding push_off)
    add_test(NAME hil_lwr.${_case}
      COMMAND ${_lwr_test} --bin ${PROJECT_BINARY_DIR}
              --work ${CMAKE_CURRENT_BINARY_DIR}/${_case} ${_case})
    # COST: 17 to 22 s each (measured, 2-core machine): started early by ctest -j
    set_tests_properties(hil_lwr.${_case} PROPERTIES LABELS "hil;phri" TIMEOUT 400 COST 20
                         REQUIRED_FILES "${_lwr_bins}")
  endforeach()
endif()
