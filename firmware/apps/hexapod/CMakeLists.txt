# Firmware image of the seed 003 hexapod: cyclic executive at 2 kHz with six CiA 402 force
# drives (nodes 1..6) and the laws CF-FF, P-FF, P-SM, P-SM' (controller.law). On the host it
# becomes the process hexapod-firmware; for the Cortex-M presets it is built as a library.
add_library(fw_app_hexapod STATIC hexapod_firmware.cpp)
target_include_directories(fw_app_hexapod PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_app_hexapod PUBLIC fw_runtime fw_hexapod_control hal_interface
                      PRIVATE mc_warnings)
if(NOT CMAKE_CROSSCOMPILING)
  mc_add_host_image(NAME hexapod-firmware LIBS fw_app_hexapod)
endif()
