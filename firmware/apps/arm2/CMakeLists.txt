# Firmware image of the vertical 2-link arm (seed 000): cyclic executive + the law selected by
# controller.law (PD with gravity compensation, or the seed 000 contour laws and baselines). On
# the host it becomes the process arm2-firmware; for the Cortex-M presets it is built as a
# library (the MCU image with its own entry comes later).
add_library(fw_app_arm2 STATIC arm2_firmware.cpp)
target_include_directories(fw_app_arm2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_app_arm2 PUBLIC fw_runtime fw_control fw_contour_control hal_interface
                      PRIVATE mc_warnings)
if(NOT CMAKE_CROSSCOMPILING)
  mc_add_host_image(NAME arm2-firmware LIBS fw_app_arm2)
endif()
