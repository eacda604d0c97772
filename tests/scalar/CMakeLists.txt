# Scalar type of the control laws (issue 8): the double and the float instantiation of each law
# side by side in closed loop against the tests' simulated plants, with a derived error bound;
# no heap use in the float path; Google Benchmark of the float and the double step.
mc_add_gtest(NAME scalar_side_by_side_test
  SOURCES side_by_side_test.cpp
  LIBS fw_contour_control fw_control mc_test_alloc_hooks
  LABELS unit control)

find_package(benchmark REQUIRED)
add_executable(bench_scalar bench_scalar.cpp)
target_link_libraries(bench_scalar PRIVATE fw_contour_control fw_control benchmark::benchmark
                      mc_warnings)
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

# Seed 004's quaternion and pose tools in float beside double (bounds derived in the file).
mc_add_gtest(NAME scalar_quaternion_test
  SOURCES quaternion_scalar_test.cpp
  LIBS fw_math Eigen3::Eigen
  LABELS unit math)

# The LWR4+ model (seed 004) in float beside double (bounds derived in the file).
mc_add_gtest(NAME scalar_lwr4_test
  SOURCES lwr4_scalar_test.cpp
  LIBS fw_model_lwr4
  LABELS unit math)

# Seed 003's hexapod laws (P-SM, CF-FF) in float beside double in closed loop against the hexapod
# tests' simulated machine (bounds derived in the file); the float laws heap-free. Labels
# control closedloop, outside the sanitizer pass like hexapod_closed_loop_test (0.2 s in the
# release tree, 3 min under ASan in Debug).
mc_add_gtest(NAME scalar_hexapod_test
  SOURCES hexapod_scalar_test.cpp
  LIBS fw_hexapod_control mc_test_alloc_hooks
  LABELS control closedloop)
