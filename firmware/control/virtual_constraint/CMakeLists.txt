# Seed 004 passive virtual-constraint pHRI controller (GAC) for the LWR4+, with the baselines
# (gravity compensation only, dissipative virtual fixture). Heap-free.
add_library(fw_virtual_constraint STATIC src/virtual_constraint.cpp src/phri_baselines.cpp)
target_include_directories(fw_virtual_constraint PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_virtual_constraint PUBLIC fw_phri_tasks fw_model_lwr4 fw_math
                      Eigen3::Eigen mc_firmware_flags PRIVATE mc_warnings)
