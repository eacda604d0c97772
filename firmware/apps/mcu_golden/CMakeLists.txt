# Golden vectors of every control law (see include/mcu_golden/golden_cases.hpp): the case
# classes are shared by the host recorder (tests/mcu/golden_gen.cpp) and by one bare-metal image
# per law, which replays the committed vectors (golden/*.inc) on the Cortex-M presets
# (tests/mcu runs them under qemu, label mcu).
#
# Regenerate the vectors after a change of a law (host build tree):
#   cmake --build BUILD --target mcu-golden-update
add_library(mcu_golden_cases INTERFACE)
target_include_directories(mcu_golden_cases INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                      ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcu_golden_cases INTERFACE fw_contour_control fw_control
                      fw_virtual_constraint fw_hexapod_control fw_impedance mc_firmware_flags)

# Pairs: law (vectors golden/<law>.inc, image mcu_golden_<law>), case class.
set(MC_GOLDEN_LAWS
    contour_index ContourIndexCase
    tn_normal TnNormalCase
    computed_torque ComputedTorqueCase
    joint_pd JointPdCase
    virtual_constraint VirtualConstraintCase
    hexapod_p_sm HexapodPsmCase
    hexapod_cf_ff HexapodCfffCase
    impedance_es ImpedanceEsCase
    torque_impedance TorqueImpedanceCase)

if(CMAKE_CROSSCOMPILING)
  list(LENGTH MC_GOLDEN_LAWS n)
  math(EXPR last "${n} - 2")
  foreach(i RANGE 0 ${last} 2)
    math(EXPR j "${i} + 1")
    list(GET MC_GOLDEN_LAWS ${i} law)
    list(GET MC_GOLDEN_LAWS ${j} case_class)
    mc_add_mcu_image(NAME mcu_golden_${law} SOURCES mcu_golden.cpp LIBS mcu_golden_cases)
    target_compile_definitions(mcu_golden_${law} PRIVATE
      MC_GOLDEN_CASE=${case_class} MC_GOLDEN_VECTORS=${law}
      "MC_GOLDEN_INC=\"golden/${law}.inc\"" "MC_MCU_NAME=\"${MC_MCU_NAME}\"")
  endforeach()
endif()
