# Bare-metal images run under qemu-system-arm (mc_mcu_run_command, mc_add_mcu_test:
# tests/CMakeLists.txt).
foreach(preset cortex-m7 cortex-m4f)
  mc_mcu_run_command(cmd ${preset} mcu_selftest)
  add_test(NAME mcu.${preset}.selftest COMMAND ${cmd})
  # the runner must report a failing image as a failure: an image with one planted failing check
  mc_mcu_run_command(cmd ${preset} mcu_selftest_planted_failure)
  add_test(NAME mcu.${preset}.planted_failure_is_reported COMMAND ${cmd})
  set_tests_properties(mcu.${preset}.selftest mcu.${preset}.planted_failure_is_reported
    PROPERTIES LABELS "mcu" SKIP_RETURN_CODE 77 TIMEOUT 600)
  set_tests_properties(mcu.${preset}.planted_failure_is_reported PROPERTIES
    PASS_REGULAR_EXPRESSION "FAIL planted failure.*mcu selftest: 1 failures.*exit status 1")
endforeach()

# Golden vectors (firmware/apps/mcu_golden): every law on both FPU targets, and on the FPU-less
# M3 (double in software, as on the M4F), replays the committed vectors and must agree with the
# host within its tolerance (exit status 0, the report line says PASS).
foreach(law contour_index tn_normal computed_torque joint_pd virtual_constraint hexapod_p_sm
            hexapod_cf_ff impedance_es torque_impedance)
  mc_add_mcu_test(NAME golden.${law} IMAGE mcu_golden_${law}
    PRESETS cortex-m7 cortex-m4f cortex-m3 PASS "golden [^\n]*: PASS")
endforeach()

# Golden vectors (firmware/apps/mcu_golden): the recorder, and target mcu-golden-update that
# rewrites the committed vectors from a host closed-loop run of every law.
add_executable(mcu_golden_gen golden_gen.cpp)
target_link_libraries(mcu_golden_gen PRIVATE mcu_golden_cases plant_mechanics mc_warnings)
add_custom_target(mcu-golden-update
  COMMAND mcu_golden_gen --out ${PROJECT_SOURCE_DIR}/firmware/apps/mcu_golden/golden
  DEPENDS mcu_golden_gen
  COMMENT "recording the golden vectors into firmware/apps/mcu_golden/golden"
  VERBATIM)

# The committed vectors replayed on the host (also under ASan in the sanitizer tree).
mc_add_gtest(NAME mcu_golden_host_test
  SOURCES golden_host_test.cpp
  LIBS mcu_golden_cases
  LABELS unit mcu)

# Fixed-point tangential PD against double (host), and on the targets (the Cortex-M3 has no FPU).
mc_add_gtest(NAME mcu_fixed_point_host_test
  SOURCES tangential_pd_q_test.cpp
  LIBS fw_fixed_control mcu_golden_cases
  LABELS unit mcu)
# Fixed-point observer (16) and K_D (s1 - s2) of seed 003 against double (host: the committed
# circle and square runs and 1 s of each in closed loop), and on the targets.
mc_add_gtest(NAME mcu_hexapod_observer_q_test
  SOURCES hexapod_observer_q_test.cpp
  LIBS fw_fixed_control mcu_golden_cases
  LABELS unit mcu)
# The closed-loop part (0.3 s in the release tree, some 100 s under ASan): label mcu, not unit.
mc_add_gtest(NAME mcu_hexapod_observer_q_closed_loop_test
  SOURCES hexapod_observer_q_test.cpp
  LIBS fw_fixed_control mcu_golden_cases
  LABELS mcu closedloop)
target_compile_definitions(mcu_hexapod_observer_q_closed_loop_test PRIVATE
  MC_OBSERVER_Q_CLOSED_LOOP)
mc_add_mcu_test(NAME fixed_point.hexapod_observer IMAGE mcu_fixed_hexapod_observer
  PRESETS cortex-m3 cortex-m7 cortex-m4f PASS "fixed-point hexapod-observer [^\n]*: PASS")
mc_add_mcu_test(NAME fixed_point.tangential_pd IMAGE mcu_fixed_tangential_pd
  PRESETS cortex-m3 cortex-m7 cortex-m4f PASS "fixed-point tangential-pd [^\n]*: PASS")
mc_mcu_run_command(cmd cortex-m3 mcu_selftest)
add_test(NAME mcu.cortex-m3.selftest COMMAND ${cmd})
set_tests_properties(mcu.cortex-m3.selftest PROPERTIES LABELS "mcu" SKIP_RETURN_CODE 77 TIMEOUT 600)
