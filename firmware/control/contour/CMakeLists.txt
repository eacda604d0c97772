# Contour-following laws of seed 000 (Chen & Peng) and their baselines, each behind
# runtime::ControlLaw: ContourIndexController (the proposed law), TnNormalController (the same
# law on the normal error) and ComputedTorqueController (joint-space computed torque on the
# inverse-kinematics references).
file(GLOB FW_CONTOUR_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(fw_contour_control STATIC ${FW_CONTOUR_CONTROL_SOURCES})
target_include_directories(fw_contour_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_contour_control PUBLIC fw_contour fw_models fw_runtime mc_firmware_flags
                      PRIVATE mc_warnings)
