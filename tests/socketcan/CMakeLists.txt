# SocketCAN backend (hal_linux::SocketCanBus).
#  - test_socketcan: every test; on a kernel without CAN or without vcan0/vcan1/vcan2 the kernel
#    tests skip with the reason, the pure ones (error frames, options, filters, messages) run.
#  - socketcan_vcan_vm (label vcan): the same tests, statically linked, inside Debian's kernel
#    under qemu (tools/vcan-vm), where skipping is a failure. It skips (exit 77) only where qemu or
#    the kernel package cannot be installed.
# The sources compile once (an object library) into both binaries.
add_library(socketcan_test_objects OBJECT socketcan_pure_test.cpp socketcan_vcan_test.cpp)
target_link_libraries(socketcan_test_objects PRIVATE hal_linux GTest::gtest mc_warnings)

mc_add_gtest(NAME test_socketcan
  SOURCES $<TARGET_OBJECTS:socketcan_test_objects>
  LIBS hal_linux
  LABELS unit bus socketcan)

# The kernel tests share vcan0..2 and would see each other's frames when ctest -j runs them side
# by side on a host with CAN: a CTest include file (run after discovery) serialises them.
set(SOCKETCAN_LOCK_SCRIPT ${CMAKE_CURRENT_BINARY_DIR}/socketcan_lock.cmake)
file(WRITE ${SOCKETCAN_LOCK_SCRIPT} "\
foreach(t IN LISTS test_socketcan_TESTS)
  if(t MATCHES \"^SocketCanVcan[.]\")
    set_tests_properties(\"\${t}\" PROPERTIES RESOURCE_LOCK socketcan_vcan)
  endif()
endforeach()
")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${SOCKETCAN_LOCK_SCRIPT})

# The static twin for the VM's initramfs (no shared libraries there). Sanitizer runtimes do not
# link statically, so sanitizer builds leave it out.
if(NOT MC_SANITIZE)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -static)
  check_cxx_source_compiles("int main() { return 0; }" MC_CAN_LINK_STATIC)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(MC_CAN_LINK_STATIC)
    add_executable(test_socketcan_static $<TARGET_OBJECTS:socketcan_test_objects>)
    target_link_libraries(test_socketcan_static PRIVATE hal_linux GTest::gtest GTest::gtest_main
                                                        mc_warnings)
    target_link_options(test_socketcan_static PRIVATE -static)

    add_test(NAME socketcan_vcan_vm
      COMMAND bash ${PROJECT_SOURCE_DIR}/tools/vcan-vm/run-vcan-vm.sh
              --work-dir ${CMAKE_CURRENT_BINARY_DIR}/vcan-vm
              --cache ${PROJECT_BINARY_DIR}/vcan-vm-cache
              $<TARGET_FILE:test_socketcan_static>)
    set_tests_properties(socketcan_vcan_vm PROPERTIES
      LABELS vcan
      SKIP_RETURN_CODE 77
      TIMEOUT 900)
  else()
    message(STATUS "socketcan: no static C++ runtime, the vcan VM test is not registered")
  endif()
endif()
