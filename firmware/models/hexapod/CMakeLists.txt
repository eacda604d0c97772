# The firmware's model of the seed 003 hexapod: inverse kinematics, the strut velocity map
# (inverse Jacobian), actuator accelerations, the rigid-body regressor A(x, v, a) (10 parameters)
# and the friction regressor A_f (14 parameters). Fixed-size Eigen only; independent of plant_sim.
add_library(fw_hexapod_model STATIC src/hexapod_model.cpp)
target_include_directories(fw_hexapod_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_hexapod_model PUBLIC Eigen3::Eigen mc_firmware_flags PRIVATE mc_warnings)
