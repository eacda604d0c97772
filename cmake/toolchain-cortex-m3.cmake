# Cortex-M3 without FPU (qemu mps2-an385; an STM32F1/F2-class part): floating point is
# software (libgcc), which is what the fixed-point control paths avoid.
set(MC_MCU_CPU_FLAGS "-mthumb -mcpu=cortex-m3 -mfloat-abi=soft")
set(MC_MCU_NAME cortex-m3)
include(${CMAKE_CURRENT_LIST_DIR}/toolchain-cortex-m-common.cmake)
