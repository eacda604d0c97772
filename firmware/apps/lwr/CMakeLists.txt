# Firmware image of the KUKA LWR4+ (seed 004): cyclic executive with 7 axes, the passive
# virtual-constraint law (gac) or a baseline (dc, gc) on the cutting or folding task, the human's
# wrench from the F/T sensor node on the bus.
# The F/T frame (header only): shared with the plant's sensor node.
add_library(fw_lwr_ft_frame INTERFACE)
target_include_directories(fw_lwr_ft_frame INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_lwr_ft_frame INTERFACE fw_protocol hal_interface)

add_library(fw_app_lwr STATIC lwr_firmware.cpp)
target_include_directories(fw_app_lwr PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fw_app_lwr PUBLIC fw_runtime fw_virtual_constraint fw_lwr_ft_frame
                      hal_interface PRIVATE mc_warnings)
if(NOT CMAKE_CROSSCOMPILING)
  mc_add_host_image(NAME lwr-firmware LIBS fw_app_lwr)
endif()
