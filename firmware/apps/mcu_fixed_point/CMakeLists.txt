# Fixed-point inner loops for FPU-less parts (include/fixed_control) and their bare-metal check
# image: seed 000's tangential PD in Q formats against the double law over the recorded circle
# run (golden vectors of firmware/apps/mcu_golden), with its instruction count; run on the
# Cortex-M3 (and the FPU targets) by tests/mcu.
add_library(fw_fixed_control INTERFACE)
target_include_directories(fw_fixed_control INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fw_fixed_control INTERFACE fw_math mc_firmware_flags)

if(CMAKE_CROSSCOMPILING)
  mc_add_mcu_image(NAME mcu_fixed_tangential_pd SOURCES mcu_fixed_tangential_pd.cpp
                   LIBS fw_fixed_control mcu_golden_cases)
  target_compile_definitions(mcu_fixed_tangential_pd PRIVATE "MC_MCU_NAME=\"${MC_MCU_NAME}\"")
endif()
