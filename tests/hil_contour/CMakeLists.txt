# System tests of seed 000's contour following over the bus (tools/hil run arm2-contour-circle,
# arm2-contour-ellipse with the three controllers) on the plant process and firmware image of this
# build tree. One CTest test per case of hil_contour_test.py; run folders below the build tree.
# Labels: hil, contour. About 80 s of wall time together on the 2-core CI machine.
set(_test ${CMAKE_CURRENT_SOURCE_DIR}/hil_contour_test.py)
set(_bins
  ${PROJECT_BINARY_DIR}/plant_sim/arm2_plant/arm2-plant
  ${PROJECT_BINARY_DIR}/firmware/apps/arm2/arm2-firmware
  ${PROJECT_BINARY_DIR}/tools/canlog/canlog
  ${PROJECT_BINARY_DIR}/tools/candecode/candecode)

# case timeout
set(_cases
  "ellipse_distance 60"
  "circle 180"
  "ellipse 180"
  "switching_gain 240"
  "refuse 60")
foreach(c IN LISTS _cases)
  separate_arguments(c)
  list(GET c 0 _name)
  list(GET c 1 _timeout)
  add_test(NAME hil_contour.${_name}
    COMMAND ${_test} --bin ${PROJECT_BINARY_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/${_name}
            ${_name})
  # COST (ctest -j starts the longest first): the timeout's tenth, about the measured seconds
  math(EXPR _cost "${_timeout} / 10")
  set_tests_properties(hil_contour.${_name} PROPERTIES LABELS "hil;contour" TIMEOUT ${_timeout}
                       COST ${_cost})
  if(NOT _name STREQUAL "ellipse_distance")
    set_tests_properties(hil_contour.${_name} PROPERTIES REQUIRED_FILES "${_bins}")
  endif()
endforeach()
