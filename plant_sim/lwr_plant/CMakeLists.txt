# lwr-plant: drives, mechanics (Orocos KDL), simulated hand, virtual sphere and F/T sensor node of
# the seed 004 LWR4+ set-up, as one process on the bus. Reuses plant_drives (DriveNode) and the
# arm2 plant's drive model header (torque response, encoder) without changing it; the F/T frame
# comes from the firmware image's header-only frame definition (fw_lwr_ft_frame).
find_package(orocos_kdl REQUIRED)
add_library(plant_lwr_mechanics STATIC lwr_dynamics.cpp human_model.cpp)
target_include_directories(plant_lwr_mechanics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(plant_lwr_mechanics PUBLIC ${orocos_kdl_LIBRARIES} Eigen3::Eigen
                      PRIVATE mc_warnings)
add_executable(lwr-plant lwr_plant_main.cpp lwr_plant.cpp)
target_include_directories(lwr-plant PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../arm2_plant)
target_link_libraries(lwr-plant PRIVATE plant_process plant_lwr_mechanics plant_drives fw_lwr_ft_frame hal_linux
                      mc_warnings)
