# Seed 002 (impedance control with a disturbance observer, extremum seeking and a CPG reference)
# for the 2-joint arm in contact: the CPG generator (2)-(13), the cost (14), the extremum-seeking
# loop of Section 2.2, the force weight (15), the impedance vector (16)-(17), the observer
# (18)-(19), the law (21) and the baselines, each law behind runtime::ControlLaw.
file(GLOB FW_IMPEDANCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(fw_impedance STATIC ${FW_IMPEDANCE_SOURCES})
target_include_directories(fw_impedance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_impedance PUBLIC fw_runtime Eigen3::Eigen mc_firmware_flags PRIVATE mc_warnings)
