# Seed 000's contour laws and the joint PD in float beside double: closed loop against the
# contours' true arm, the float and double step on the host (bench) and on the Cortex-M targets.
mc_add_gtest(NAME scalar_side_by_side_test
  SOURCES side_by_side_test.cpp
  LIBS fw_contour_control fw_control mc_test_alloc_hooks mc_test_common
  LABELS unit control)

find_package(benchmark REQUIRED)
add_executable(bench_scalar bench_scalar.cpp)
target_link_libraries(bench_scalar PRIVATE fw_contour_control fw_control mc_test_common
                      benchmark::benchmark mc_warnings)
add_test(NAME bench.scalar
  COMMAND bench_scalar --benchmark_min_time=0.05 --benchmark_repetitions=5
          --benchmark_report_aggregates_only=true
          --benchmark_out=${CMAKE_CURRENT_BINARY_DIR}/bench_scalar.json
          --benchmark_out_format=json)
set_tests_properties(bench.scalar PROPERTIES LABELS bench TIMEOUT 300)

# The cost of each law's update() in double and in float on the Cortex-M targets
# (firmware/control/contour/mcu/scalar_step_cost.cpp under qemu-system-arm; tools/mcu-run builds
# the cross tree on demand, skips with 77 where the toolchain or qemu is missing).
foreach(preset cortex-m7 cortex-m4f)
  add_test(NAME mcu.${preset}.scalar_step_cost
    COMMAND ${PROJECT_SOURCE_DIR}/tools/mcu-run ${preset} contour_scalar_step_cost)
  set_tests_properties(mcu.${preset}.scalar_step_cost PROPERTIES LABELS "mcu" SKIP_RETURN_CODE 77
    TIMEOUT 600 PASS_REGULAR_EXPRESSION "scalar-step: 0 failures.*exit status 0")
endforeach()
