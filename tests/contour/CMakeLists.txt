# Seed 000 contour following: contour generation (firmware/trajectory/contour) and the laws with
# their baselines (firmware/control/contour).
mc_add_gtest(NAME contour_generation_test
  SOURCES contour_generation_test.cpp
  LIBS fw_contour fw_runtime
  LABELS unit control contour)

mc_add_gtest(NAME contour_law_test
  SOURCES vcs_transform_test.cpp contour_law_test.cpp
  LIBS fw_contour_control
  LABELS unit control contour
  TIMEOUT 300)

mc_add_gtest(NAME contour_closed_loop_test
  SOURCES closed_loop_test.cpp
  LIBS fw_contour_control
  LABELS unit control contour
  TIMEOUT 600)

# Separate binary: it replaces the global allocation functions to count heap use.
mc_add_gtest(NAME contour_alloc_test
  SOURCES alloc_test.cpp
  LIBS fw_contour_control mc_test_alloc_hooks mc_test_common
  LABELS unit control contour)


# One update() of each law (Google Benchmark; figures only, never fails on a slow machine).
find_package(benchmark REQUIRED)
add_executable(bench_contour bench_contour.cpp)
target_link_libraries(bench_contour PRIVATE fw_contour_control mc_test_common benchmark::benchmark
                      mc_warnings)
add_test(NAME bench.contour
  COMMAND bench_contour --benchmark_min_time=0.05 --benchmark_repetitions=5
          --benchmark_report_aggregates_only=true
          --benchmark_out=${CMAKE_CURRENT_BINARY_DIR}/bench_contour.json
          --benchmark_out_format=json)
set_tests_properties(bench.contour PROPERTIES LABELS bench TIMEOUT 300)
