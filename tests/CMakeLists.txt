# Test suites. Each subfolder mirrors a part of the tree and has its own CMakeLists.txt that calls
# mc_add_gtest(); labels select subsets with `ctest -L LABEL`.
find_package(GTest REQUIRED)
include(GoogleTest)

# mc_unit_tests: every binary the tests labelled unit run (tools/test builds only this target in
# the sanitizer tree, where only `ctest -L unit` runs). mc_add_gtest() adds the test binaries of
# label unit; mc_add_unit_deps() what other unit tests execute (tools, firmware, plant processes).
add_custom_target(mc_unit_tests)
function(mc_add_unit_deps)
  add_dependencies(mc_unit_tests ${ARGN})
endfunction()

# mc_add_gtest(NAME name SOURCES a.cpp ... LIBS lib ... LABELS unit protocol ... [TIMEOUT s])
function(mc_add_gtest)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main mc_warnings)
  gtest_discover_tests(${T_NAME} PROPERTIES TIMEOUT ${T_TIMEOUT} DISCOVERY_TIMEOUT 60)
  if("unit" IN_LIST T_LABELS)
    mc_add_unit_deps(${T_NAME})
  endif()
  # Labels are set after discovery by an extra CTest include file: passed through
  # gtest_discover_tests(PROPERTIES LABELS a;b) a list is flattened into separate words, which
  # keeps only the first label and shifts the properties after it.
  set(_labels_file ${CMAKE_CURRENT_BINARY_DIR}/${T_NAME}_labels.cmake)
  file(WRITE ${_labels_file}
    "foreach(t IN LISTS ${T_NAME}_TESTS)\n"
    "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${T_LABELS}\")\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_labels_file})
endfunction()

# mc_add_benchmark(NAME bench_x SOURCES a.cpp ... LIBS lib ... [TEST bench.x] [MIN_TIME s]
#                  [REPETITIONS n] [TIMEOUT s])
# A Google Benchmark binary and its CTest entry (default bench.x for bench_x; label bench: it
# prints its figures, writes them as JSON next to the binary and never fails on a slow machine).
find_package(benchmark REQUIRED)
function(mc_add_benchmark)
  cmake_parse_arguments(B "" "NAME;TEST;MIN_TIME;REPETITIONS;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT B_TEST)
    string(REGEX REPLACE "^bench_" "bench." B_TEST ${B_NAME})
  endif()
  foreach(opt MIN_TIME:0.05 REPETITIONS:5 TIMEOUT:300)
    string(REPLACE ":" ";" kv ${opt})
    list(GET kv 0 k)
    list(GET kv 1 v)
    if(NOT B_${k})
      set(B_${k} ${v})
    endif()
  endforeach()
  add_executable(${B_NAME} ${B_SOURCES})
  target_link_libraries(${B_NAME} PRIVATE ${B_LIBS} benchmark::benchmark mc_warnings)
  add_test(NAME ${B_TEST}
    COMMAND ${B_NAME} --benchmark_min_time=${B_MIN_TIME} --benchmark_repetitions=${B_REPETITIONS}
            --benchmark_report_aggregates_only=true
            --benchmark_out=${CMAKE_CURRENT_BINARY_DIR}/${B_NAME}.json --benchmark_out_format=json)
  set_tests_properties(${B_TEST} PROPERTIES LABELS bench TIMEOUT ${B_TIMEOUT})
endfunction()

# Bare-metal images under qemu-system-arm: tools/mcu-run builds the cross preset on demand, in
# build/<preset>, or in ${MC_MCU_BUILD_DIR_PREFIX}<m7|m4f|m3> when that is set, and exits 77
# (skipped) where the cross toolchain or qemu is missing.
set(MC_MCU_BUILD_DIR_PREFIX "" CACHE STRING
    "Build trees of the cross presets for the mcu tests: PREFIX + m7, m4f, m3 (empty: build/<preset>)")
function(mc_mcu_run_command out preset image)
  set(cmd ${PROJECT_SOURCE_DIR}/tools/mcu-run ${preset} ${image})
  if(MC_MCU_BUILD_DIR_PREFIX)
    string(REPLACE "cortex-" "" short ${preset})
    list(APPEND cmd --build-dir ${MC_MCU_BUILD_DIR_PREFIX}${short})
  endif()
  set(${out} ${cmd} PARENT_SCOPE)
endfunction()

# mc_add_mcu_test(NAME suffix IMAGE image PRESETS cortex-m7 ... PASS regex)
# One test mcu.<preset>.<suffix> per preset (label mcu): the image must print what PASS matches
# and exit with status 0.
function(mc_add_mcu_test)
  cmake_parse_arguments(M "" "NAME;IMAGE;PASS" "PRESETS" ${ARGN})
  foreach(preset ${M_PRESETS})
    mc_mcu_run_command(cmd ${preset} ${M_IMAGE})
    add_test(NAME mcu.${preset}.${M_NAME} COMMAND ${cmd})
    set_tests_properties(mcu.${preset}.${M_NAME} PROPERTIES LABELS "mcu" SKIP_RETURN_CODE 77
      TIMEOUT 600 PASS_REGULAR_EXPRESSION "${M_PASS}.*exit status 0")
  endforeach()
endfunction()

file(GLOB MC_TEST_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MC_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
