# Float beside double on the Cortex-M targets (issue 8): one bare-metal image per seed that runs
# each law's double and float instantiation on the same inputs, counts the instructions of every
# step (SysTick under qemu-system-arm -icount shift=0, hal_mcu/instruction_counter.hpp) and checks
# the float efforts against the double ones within the bounds derived in tests/scalar. Run by
# tests/scalar (mcu.<preset>.scalar.<seed>, label mcu) on the M7 and the M4F, whose FPU is single
# precision. The impedance image replays the golden vectors' inputs (firmware/apps/mcu_golden).
# mcu_scalar_bounds: the float-against-double bounds the images share with tests/scalar.
add_library(mcu_scalar_bounds INTERFACE)
target_include_directories(mcu_scalar_bounds INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mcu_scalar_bounds INTERFACE fw_virtual_constraint mc_firmware_flags)

if(CMAKE_CROSSCOMPILING)
  mc_add_mcu_image(NAME mcu_scalar_contour SOURCES contour_step_cost.cpp
                   LIBS fw_contour_control fw_control mcu_golden_cases)
  mc_add_mcu_image(NAME mcu_scalar_impedance SOURCES impedance_step_cost.cpp
                   LIBS fw_impedance mcu_golden_cases)
  mc_add_mcu_image(NAME mcu_scalar_hexapod SOURCES hexapod_step_cost.cpp LIBS fw_hexapod_control)
  mc_add_mcu_image(NAME mcu_scalar_vc SOURCES vc_step_cost.cpp LIBS mcu_scalar_bounds)
endif()
