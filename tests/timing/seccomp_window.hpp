// The seccomp window of the system-call tests (syscall_test.cpp: one law in the executive;
// image_syscall_test.cpp: whole images): a filter that lets through only exit/exit_group,
// rt_sigreturn and write() on one file descriptor (the child's result pipe); every other system
// call traps (SIGSYS, SECCOMP_RET_TRAP), is counted with its number and fails with ENOSYS.
// x86-64 Linux only (the filter checks the audit architecture; elsewhere install_filter() says
// no and the tests that need it are compiled out).
#pragma once

#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <ucontext.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace seccomp_window {

/// Leaves the child at once with the bare exit_group instruction: _exit() and syscall() go
/// through the sanitizer runtimes, whose own calls (sigaltstack, gettid, mmap) the filter
/// refuses. Deliberately not [[noreturn]]: AddressSanitizer instruments calls of noreturn
/// functions with a stack unpoisoning that calls sigaltstack().
inline void child_exit(int code) {
#if defined(__x86_64__)
  __asm__ volatile("syscall" : : "a"(__NR_exit_group), "D"(code) : "rcx", "r11", "memory");
#else
  _exit(code);
#endif
}

/// What the trap handler saw: the number of trapped calls and the first eight call numbers.
struct Trapped {
  std::uint64_t count = 0;
  std::int32_t first_numbers[8] = {};
};

inline std::atomic<std::uint64_t> g_trapped{0};
inline std::int32_t g_numbers[8] = {};

inline void on_sigsys(int, siginfo_t* info, void* context) {
  const std::uint64_t n = g_trapped.fetch_add(1);
  if (n < 8) g_numbers[n] = info->si_syscall;
#if defined(__x86_64__)
  auto* uc = static_cast<ucontext_t*>(context);
  uc->uc_mcontext.gregs[REG_RAX] = -ENOSYS;
#else
  (void)context;
#endif
}

/// The trapped calls so far (safe inside the window: no system call).
inline Trapped trapped() {
  Trapped t;
  t.count = g_trapped.load();
  std::memcpy(t.first_numbers, g_numbers, sizeof(g_numbers));
  return t;
}

/// Installs the filter; write() stays allowed on `allowed_fd` only. False if it could not.
inline bool install_filter(int allowed_fd) {
#if !defined(__x86_64__)
  (void)allowed_fd;
  return false;
#else
  struct sigaction sa {};
  sa.sa_sigaction = on_sigsys;
  sa.sa_flags = SA_SIGINFO;
  if (sigaction(SIGSYS, &sa, nullptr) != 0) return false;
  sock_filter code[] = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch)),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_X86_64, 1, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP),
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_exit_group, 4, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_exit, 3, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_rt_sigreturn, 2, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_write, 2, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
      // write: only to the result pipe
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, args[0])),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, static_cast<std::uint32_t>(allowed_fd), 0, 1),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP),
  };
  sock_fprog prog{static_cast<unsigned short>(sizeof(code) / sizeof(code[0])), code};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return false;
  return syscall(SYS_seccomp, SECCOMP_SET_MODE_FILTER, 0, &prog) == 0;
#endif
}

}  // namespace seccomp_window
