# Firmware image of seed 002's 2-joint arm in contact: cyclic executive + the impedance laws of
# fw_impedance (law chosen by controller.law), a tap on the bus for the force-sensor frame. On the
# host it becomes the process arm2-impedance-firmware; for the Cortex-M presets a library.
add_library(fw_app_arm2_impedance STATIC arm2_impedance_firmware.cpp)
target_include_directories(fw_app_arm2_impedance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_app_arm2_impedance PUBLIC fw_runtime fw_impedance fw_protocol
                      hal_interface PRIVATE mc_warnings)
if(NOT CMAKE_CROSSCOMPILING)
  mc_add_host_image(NAME arm2-impedance-firmware LIBS fw_app_arm2_impedance)
endif()
