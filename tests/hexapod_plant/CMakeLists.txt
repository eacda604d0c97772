# Hexapod plant (plant_sim/hexapod_plant): mechanics unit tests.
mc_add_gtest(NAME hexapod_plant_mechanics_test
  SOURCES mechanics_test.cpp
  LIBS hexapod_mechanics
  LABELS unit plant)

# Test-only copy of the mechanics as first written: the reference the library must reproduce bit
# for bit (mechanics_bitexact_test) and the baseline of its benchmark. Optimised like the library.
add_library(hexapod_mechanics_reference STATIC mechanics_reference.cpp)
target_include_directories(hexapod_mechanics_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hexapod_mechanics_reference PUBLIC Eigen3::Eigen PRIVATE mc_warnings)
target_compile_options(hexapod_mechanics_reference PRIVATE $<$<CONFIG:Debug>:-O2>)

mc_add_gtest(NAME hexapod_plant_mechanics_bitexact_test
  SOURCES mechanics_bitexact_test.cpp
  LIBS hexapod_mechanics hexapod_mechanics_reference
  LABELS unit plant)

# acceleration() and step_rk4 of the library beside the reference (Google Benchmark).
mc_add_benchmark(NAME bench_hexapod_mechanics SOURCES bench_hexapod_mechanics.cpp
  LIBS hexapod_mechanics hexapod_mechanics_reference)

# The hexapod-plant process against a scripted controller (fork/exec, user-space bus).
mc_add_gtest(NAME hexapod_plant_process_test
  SOURCES plant_process_test.cpp
  LIBS hal_linux fw_protocol
  LABELS unit plant
  TIMEOUT 120)
add_dependencies(hexapod_plant_process_test hexapod-plant)
target_compile_definitions(hexapod_plant_process_test PRIVATE
  HEXAPOD_PLANT_BIN="$<TARGET_FILE:hexapod-plant>")


# System tests (labels hil, hexapod; release tree): tools/hil run of the three hexapod scenarios
# with the four controllers each, on the plant process and firmware image of this build tree.
# One CTest test per case of hil_hexapod_test.py; run folders below the build tree. About 100 s
# of wall time together. The seed's claims are hard checks (--claims) where the firmware's
# defaults (latency compensation, identified p_hat, Table 2's boundary layers) reproduce them:
# the circle's and the square's ordering RMS(cf-ff) > RMS(p-ff) > RMS(p-sm). The offset case
# checks everything else and prints its claim with the numbers: P-SM' (Table 2's epsilon / 4)
# oscillates with the bus's command latency even compensated, so it overshoots more than P-SM
# (the seed 003 section of the README; hil_hexapod_test.py --claims offset turns it into a check).
set(_hex_test ${CMAKE_CURRENT_SOURCE_DIR}/hil_hexapod_test.py)
set(_hex_bins
  ${PROJECT_BINARY_DIR}/plant_sim/hexapod_plant/hexapod-plant
  ${PROJECT_BINARY_DIR}/firmware/apps/hexapod/hexapod-firmware
  ${PROJECT_BINARY_DIR}/tools/canlog/canlog
  ${PROJECT_BINARY_DIR}/tools/candecode/candecode)
# name case extra-argument
set(_hex_cases
  "square square --claims"
  "circle circle --claims"
  "offset offset -")
foreach(c IN LISTS _hex_cases)
  separate_arguments(c)
  list(GET c 0 _name)
  list(GET c 1 _case)
  list(GET c 2 _extra)
  if(_extra STREQUAL "-")
    set(_extra "")
  endif()
  add_test(NAME hil_hexapod.${_name}
    COMMAND ${_hex_test} --bin ${PROJECT_BINARY_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/${_name}
            ${_extra} ${_case})
  # COST: 8 to 12 s each (measured): started early by ctest -j
  set_tests_properties(hil_hexapod.${_name} PROPERTIES LABELS "hil;hexapod" TIMEOUT 240 COST 12
                       REQUIRED_FILES "${_hex_bins}")
endforeach()
