# Seed 004 (passive virtual-constraint pHRI controller): quaternion tools, the LWR4+ model, the
# task parameterisations and nearest-pose search, the control law and its baselines.
mc_add_gtest(NAME phri_tests
  SOURCES
    quaternion_test.cpp
    lwr4_model_test.cpp
    phri_tasks_test.cpp
    nearest_pose_1d_test.cpp
    virtual_constraint_test.cpp
  LIBS fw_virtual_constraint fw_phri_tasks fw_model_lwr4 fw_math
  LABELS unit control phri
  TIMEOUT 300)

# Own binary: it replaces the global allocation functions to count allocations.
mc_add_gtest(NAME phri_noalloc_tests
  SOURCES virtual_constraint_alloc_test.cpp
  LIBS fw_virtual_constraint
  LABELS unit control phri
  TIMEOUT 300)

# One control step including the nearest-pose search, and the LM problem against dlib's
# box-constrained solver when dlib is installed (Google Benchmark; label bench; prints its
# figures and never fails on a slow machine).
# The dlib comparison is opt-in (-DMC_BENCH_WITH_DLIB=ON with libdlib-dev installed): dlib's
# headers need RTTI, and the benchmark then references type information of the firmware's
# polymorphic task classes, which are built without RTTI.
option(MC_BENCH_WITH_DLIB "Compare the nearest-pose search with dlib's solver in bench_phri" OFF)
if(MC_BENCH_WITH_DLIB)
  find_package(dlib REQUIRED)
endif()
mc_add_benchmark(NAME bench_phri SOURCES bench_phri.cpp
  LIBS fw_virtual_constraint MIN_TIME 0.1 TIMEOUT 600)
if(dlib_FOUND)
  target_link_libraries(bench_phri PRIVATE dlib::dlib)
  # dlib's headers need exceptions and RTTI, which the firmware libraries' usage flags turn
  # off; source-file options come after those on the command line.
  set_source_files_properties(bench_phri.cpp PROPERTIES COMPILE_OPTIONS "-fexceptions;-frtti")
  if(MC_SANITIZE)
    # UBSan's vptr check reads the type information of the firmware's polymorphic classes,
    # which are built without RTTI.
    set_source_files_properties(bench_phri.cpp PROPERTIES
      COMPILE_OPTIONS "-fexceptions;-frtti;-fno-sanitize=vptr")
  endif()
  target_compile_definitions(bench_phri PRIVATE MC_HAVE_DLIB=1)
endif()

# The seed 004 HIL set-up's parts: the F/T frame and its bus tap (firmware/apps/lwr), the
# plant's KDL mechanics, hand and sphere (plant_sim/lwr_plant).
if(TARGET fw_app_lwr AND TARGET plant_lwr_mechanics)
  mc_add_gtest(NAME lwr_hil_parts_tests
    SOURCES lwr_hil_parts_test.cpp
    LIBS fw_app_lwr plant_lwr_mechanics
    LABELS unit phri plant
    TIMEOUT 120)
endif()

# The firmware's LWR4+ model against Orocos KDL on the same chain, built from the Model's own
# numbers (lwr4_kdl_chain.hpp): agreement on a few configurations (lwr4_kdl_tests), and the
# agreement on 1000 configurations then the cost of each function and the ratio KDL / ours
# (bench_lwr4_kdl).
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND)
  mc_add_gtest(NAME lwr4_kdl_tests
    SOURCES lwr4_kdl_test.cpp
    LIBS fw_model_lwr4 ${orocos_kdl_LIBRARIES}
    LABELS unit phri
    TIMEOUT 120)
  mc_add_benchmark(NAME bench_lwr4_kdl SOURCES bench_lwr4_kdl.cpp
    LIBS fw_model_lwr4 ${orocos_kdl_LIBRARIES})
  target_include_directories(lwr4_kdl_tests SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_include_directories(bench_lwr4_kdl SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  # KDL's headers build under the firmware libraries' usage flags (no exceptions, no RTTI,
  # EIGEN_NO_MALLOC): its heap-allocated Eigen objects are allocated inside liborocos-kdl.
endif()
