# Contour-following laws of seed 000 (Chen & Peng) and their baselines, each behind
# runtime::ControlLaw: ContourIndexController (the proposed law), TnNormalController (the same
# law on the normal error) and ComputedTorqueController (joint-space computed torque on the
# inverse-kinematics references).
file(GLOB FW_CONTOUR_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(fw_contour_control STATIC ${FW_CONTOUR_CONTROL_SOURCES})
target_include_directories(fw_contour_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_contour_control PUBLIC fw_contour fw_models fw_runtime mc_firmware_flags
                      PRIVATE mc_warnings)

# On the Cortex-M presets: a bare-metal image that counts the instructions of one update() of
# each law in double and in float (run under qemu-system-arm with -icount shift=0; see the
# source; tests/scalar runs it, label mcu).
if(CMAKE_CROSSCOMPILING)
  mc_add_mcu_image(NAME contour_scalar_step_cost SOURCES mcu/scalar_step_cost.cpp
                   LIBS fw_contour_control fw_control)
endif()
