# Timing and determinism: the cycle's system calls (seccomp, unit), the host timing report and
# the lockstep determinism runs (release tree, tools/hil).
mc_add_gtest(NAME cycle_syscall_test
  SOURCES syscall_test.cpp
  LIBS fw_runtime fw_control hal_linux
  LABELS unit runtime)
