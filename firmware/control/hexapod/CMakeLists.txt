# Seed 003 hexapod: desired motions (circle, square, square with an offset start) and the laws
# CF-FF, P-FF (15)-(17), P-SM (36)-(38) and P-SM' behind runtime::ControlLaw.
file(GLOB FW_HEXAPOD_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(fw_hexapod_control STATIC ${FW_HEXAPOD_CONTROL_SOURCES})
target_include_directories(fw_hexapod_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_hexapod_control PUBLIC fw_hexapod_model fw_runtime mc_firmware_flags
                      PRIVATE mc_warnings)
