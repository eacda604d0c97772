# Bus schedule calculator: frame lengths (can_timing.hpp), exact stuffing, response-time analysis,
# the robots' frame sets and the bus-schedule CLI.
mc_add_gtest(NAME schedule_tests
  SOURCES can_timing_test.cpp can_stuffing_test.cpp bus_schedule_test.cpp robot_sets_test.cpp
  LIBS fw_protocol bus_schedule_sets
  LABELS unit protocol schedule)
# mc_add_gtest() hands the label list to gtest_discover_tests() unescaped, so only the first label
# reaches the discovered tests; this file, read by ctest after the discovered list, sets all three.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/schedule_labels.cmake
  "if(DEFINED schedule_tests_TESTS)\n"
  "  set_tests_properties(\${schedule_tests_TESTS} PROPERTIES LABELS \"unit;protocol;schedule\")\n"
  "endif()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
  ${CMAKE_CURRENT_BINARY_DIR}/schedule_labels.cmake)

if(TARGET bus-schedule)
  # Usage errors: exit status 2 and a message naming the problem.
  foreach(args_name IN ITEMS unknown_option bad_robot bad_bus bad_rate missing_value low_data)
    if(args_name STREQUAL "unknown_option")
      set(args --frobnicate)
      set(expect "unknown option '--frobnicate'")
    elseif(args_name STREQUAL "bad_robot")
      set(args --robot quadruped)
      set(expect "invalid value 'quadruped' for --robot")
    elseif(args_name STREQUAL "bad_bus")
      set(args --bus flexray)
      set(expect "invalid value 'flexray' for --bus")
    elseif(args_name STREQUAL "bad_rate")
      set(args --nominal 1x)
      set(expect "invalid value '1x' for --nominal")
    elseif(args_name STREQUAL "missing_value")
      set(args --robot)
      set(expect "option --robot needs a value")
    else()
      set(args --bus fd --data 500k)
      set(expect "unsupported bit rates")
    endif()
    add_test(NAME schedule.cli.${args_name}
      COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:bus-schedule> "-DARGS=${args}"
              "-DEXPECT_RC=2" "-DEXPECT=${expect}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
    set_tests_properties(schedule.cli.${args_name} PROPERTIES LABELS "unit;protocol;schedule")
  endforeach()

  # Verdicts: the hexapod's traffic does not fit a classical 1 Mbit/s bus (exit 1); the
  # two-drive arm does (exit 0); JSON output carries the verdict.
  add_test(NAME schedule.cli.hexapod_classic
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:bus-schedule> "-DARGS=--robot;hexapod;--bus;classic"
            -DEXPECT_RC=1 "-DEXPECT=verdict: NOT SCHEDULABLE" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
  add_test(NAME schedule.cli.arm2_classic
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:bus-schedule> "-DARGS=--robot;arm2;--bus;classic"
            -DEXPECT_RC=0 "-DEXPECT=verdict: SCHEDULABLE" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
  add_test(NAME schedule.cli.json
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:bus-schedule> "-DARGS=--robot=hexapod;--bus=classic;--json"
            -DEXPECT_RC=1 "-DEXPECT=\"schedulable\": false" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
  set_tests_properties(schedule.cli.hexapod_classic schedule.cli.arm2_classic schedule.cli.json
    PROPERTIES LABELS "unit;protocol;schedule")
  mc_add_unit_deps(bus-schedule)
endif()
