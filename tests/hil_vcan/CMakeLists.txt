# HIL over real SocketCAN (label vcan): lockstep scenarios of tools/hil run inside Debian's
# kernel under qemu over socketcan:vcan0 (tools/vcan-vm), compared with the same scenarios run by
# tools/hil over the user-space bus on the host. See hil_vcan_test.py.
#
# One line per scenario: the scenario name of tools/hil, the CMake targets of its plant and
# firmware processes (the test checks them against the scenario's module in tools/hil_lib), then
# any further `tools/hil run` options for both runs. Under emulation a control cycle takes about
# 3 to 15 ms of wall time (the host's load decides): keep the VM's share of the test under about
# a minute in all, hence the shorter runs (measured: arm2-track 2 s in 4 to 5 s of the guest's
# time, lwr-cutting 1 s in 21 s: its plant integrates at 10 kHz; the whole test 38 s).
set(HIL_VCAN_SCENARIOS
  # scenario    plant target  firmware target  options
  "arm2-track   arm2-plant    arm2-firmware    --duration 2"
  "lwr-cutting  lwr-plant     lwr-firmware     --duration 1"
)

# Targets that cannot be linked statically: lwr-plant links Orocos KDL, which Debian ships as a
# shared library only (liborocos-kdl.so). The guest gets their normal, dynamically linked binary;
# run-vcan-vm.sh --copy puts the libraries ldd lists (and the dynamic loader) at the same paths
# as on the host into the guest, where the loader finds them in its default directories.
set(HIL_VCAN_DYNAMIC_TARGETS lwr-plant)

# Static twins of the processes for the VM's initramfs (no need for their shared libraries
# there), but for HIL_VCAN_DYNAMIC_TARGETS. Sanitizer runtimes do not link statically: sanitizer
# builds leave the test out.
if(MC_SANITIZE)
  return()
endif()
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_LINK_OPTIONS -static)
check_cxx_source_compiles("int main() { return 0; }" MC_HIL_VCAN_LINK_STATIC)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT MC_HIL_VCAN_LINK_STATIC)
  message(STATUS "hil_vcan: no static C++ runtime, the HIL-over-vcan test is not registered")
  return()
endif()

# mc_static_twin(TARGET): an executable TARGET-static, linked with -static, built from the same
# sources with the same compile settings and libraries as TARGET (read from its properties, so the
# twin follows the original), written as static/TARGET in this build directory.
# A target of HIL_VCAN_DYNAMIC_TARGETS gets no twin: hil_vcan_bin(TARGET VAR) sets VAR to the
# target that goes into the guest (TARGET-static or TARGET itself).
function(hil_vcan_bin tgt var)
  if(tgt IN_LIST HIL_VCAN_DYNAMIC_TARGETS)
    set(${var} ${tgt} PARENT_SCOPE)
  else()
    set(${var} ${tgt}-static PARENT_SCOPE)
  endif()
endfunction()

function(mc_static_twin tgt)
  if(tgt IN_LIST HIL_VCAN_DYNAMIC_TARGETS)
    return()
  endif()
  set(twin ${tgt}-static)
  if(TARGET ${twin})
    return()
  endif()
  if(NOT TARGET ${tgt})
    message(FATAL_ERROR "hil_vcan: no target ${tgt} (see HIL_VCAN_SCENARIOS)")
  endif()
  get_target_property(type ${tgt} TYPE)
  if(NOT type STREQUAL "EXECUTABLE")
    message(FATAL_ERROR "hil_vcan: ${tgt} is a ${type}, not an executable")
  endif()
  get_target_property(src_dir ${tgt} SOURCE_DIR)
  get_target_property(sources ${tgt} SOURCES)
  set(twin_sources)
  foreach(s IN LISTS sources)
    if(s MATCHES "^\\$<" OR IS_ABSOLUTE "${s}")
      list(APPEND twin_sources "${s}")
    else()
      list(APPEND twin_sources "${src_dir}/${s}")
    endif()
  endforeach()
  add_executable(${twin} ${twin_sources})
  foreach(prop INCLUDE_DIRECTORIES COMPILE_DEFINITIONS COMPILE_OPTIONS COMPILE_FEATURES
               LINK_LIBRARIES LINK_OPTIONS LINK_DIRECTORIES CXX_STANDARD)
    get_target_property(v ${tgt} ${prop})
    if(v)
      set_property(TARGET ${twin} PROPERTY ${prop} "${v}")
    endif()
  endforeach()
  target_link_options(${twin} PRIVATE -static)
  set_target_properties(${twin} PROPERTIES OUTPUT_NAME ${tgt}
                                           RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/static)
endfunction()

set(_args)
set(_files)
set(_twins canlog-static)
mc_static_twin(canlog)
foreach(line IN LISTS HIL_VCAN_SCENARIOS)
  separate_arguments(f UNIX_COMMAND "${line}")
  list(LENGTH f n)
  if(n LESS 3)
    message(FATAL_ERROR "hil_vcan: scenario line '${line}' needs: scenario plant firmware")
  endif()
  list(GET f 0 scenario)
  list(GET f 1 plant)
  list(GET f 2 firmware)
  list(SUBLIST f 3 -1 options)
  list(JOIN options " " options)
  mc_static_twin(${plant})
  mc_static_twin(${firmware})
  hil_vcan_bin(${plant} plant_vm)
  hil_vcan_bin(${firmware} firmware_vm)
  list(APPEND _twins ${plant_vm} ${firmware_vm})
  list(APPEND _args --scenario
       "${scenario}:${plant}:${firmware}:$<TARGET_FILE:${plant_vm}>:$<TARGET_FILE:${firmware_vm}>:${options}")
  list(APPEND _files $<TARGET_FILE:${plant}> $<TARGET_FILE:${firmware}>
       $<TARGET_FILE:${plant_vm}> $<TARGET_FILE:${firmware_vm}>)
endforeach()
list(REMOVE_DUPLICATES _twins)

# the firmware / plant / bus tool binaries the test needs, as one target
add_custom_target(hil_vcan_binaries DEPENDS ${_twins} canlog candecode)

add_test(NAME hil_vcan_vm
  COMMAND /usr/bin/python3 -B ${CMAKE_CURRENT_SOURCE_DIR}/hil_vcan_test.py
          --bin ${PROJECT_BINARY_DIR}
          --work ${CMAKE_CURRENT_BINARY_DIR}/work
          --canlog-static $<TARGET_FILE:canlog-static>
          --vm-cache ${PROJECT_BINARY_DIR}/vcan-vm-cache
          ${_args})
# COST: about 45 s, the longest test of the release pass; ctest -j starts it first.
set_tests_properties(hil_vcan_vm PROPERTIES
  COST 45
  LABELS vcan
  SKIP_RETURN_CODE 77
  TIMEOUT 600
  REQUIRED_FILES "$<TARGET_FILE:canlog-static>;$<TARGET_FILE:canlog>;$<TARGET_FILE:candecode>;${_files}")
