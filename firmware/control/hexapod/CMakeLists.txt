# Seed 003 hexapod: desired motions (circle, square, square with an offset start) and the laws
# CF-FF, P-FF (15)-(17), P-SM (36)-(38) and P-SM' behind runtime::ControlLaw.
file(GLOB FW_HEXAPOD_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(fw_hexapod_control STATIC ${FW_HEXAPOD_CONTROL_SOURCES})
target_include_directories(fw_hexapod_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_hexapod_control PUBLIC fw_hexapod_model fw_runtime mc_firmware_flags
                      PRIVATE mc_warnings)

# On the Cortex-M presets: a bare-metal image that counts the instructions of one update() of
# P-SM and CF-FF in double and in float and checks the float efforts against the double ones
# (run under qemu-system-arm with -icount shift=0; see the source; tests/scalar/seed003.cmake
# runs it, label mcu).
if(CMAKE_CROSSCOMPILING)
  mc_add_mcu_image(NAME hexapod_scalar_step_cost SOURCES mcu/hexapod_step_cost.cpp
                   LIBS fw_hexapod_control)
endif()
