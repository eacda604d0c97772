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
mc_add_benchmark(NAME bench_contour SOURCES bench_contour.cpp
  LIBS fw_contour_control mc_test_common)
