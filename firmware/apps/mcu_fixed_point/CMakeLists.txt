# Fixed-point inner loops for FPU-less parts (include/fixed_control) and their bare-metal check
# images: seed 000's tangential PD (tangential_pd_q.hpp) and seed 003's observer (16) with the
# K_D (s1 - s2) term (hexapod_observer_q.hpp) in Q formats against the double laws over recorded
# runs (golden vectors of firmware/apps/mcu_golden), with their instruction counts; run on the
# Cortex-M3 (and the FPU targets) by tests/mcu.
add_library(fw_fixed_control INTERFACE)
target_include_directories(fw_fixed_control INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_fixed_control INTERFACE fw_math mc_firmware_flags)

if(CMAKE_CROSSCOMPILING)
  mc_add_mcu_image(NAME mcu_fixed_tangential_pd SOURCES mcu_fixed_tangential_pd.cpp
                   LIBS fw_fixed_control mcu_golden_cases)
  target_compile_definitions(mcu_fixed_tangential_pd PRIVATE "MC_MCU_NAME=\"${MC_MCU_NAME}\"")
  mc_add_mcu_image(NAME mcu_fixed_hexapod_observer SOURCES mcu_fixed_hexapod_observer.cpp
                   LIBS fw_fixed_control mcu_golden_cases)
  target_compile_definitions(mcu_fixed_hexapod_observer PRIVATE "MC_MCU_NAME=\"${MC_MCU_NAME}\"")
endif()
