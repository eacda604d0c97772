# arm2-plant: drives and mechanics of the 2-link arm (seed 000) as one process on the bus; with
# plant.contact a compliant surface at the tip and a force-sensor node (seed 002), whose frame is
# defined next to its reader in firmware/apps/arm2_impedance.
add_executable(arm2-plant arm2_plant_main.cpp arm2_plant.cpp)
target_include_directories(arm2-plant PRIVATE ${PROJECT_SOURCE_DIR}/firmware/apps/arm2_impedance)
target_link_libraries(arm2-plant PRIVATE plant_process plant_drives plant_mechanics hal_linux
                      mc_warnings)
