// no_namespaces COMMAND [ARGS...]: runs COMMAND where no namespace can be made, as in a
// container under a default seccomp profile (Docker's, Podman's): a seccomp filter makes
// unshare(), setns() and clone() with namespace flags fail with EPERM, and clone3() with ENOSYS
// (its flags are behind a pointer a filter cannot read, so such profiles refuse it and glibc
// falls back to clone()). The filter is inherited by every child and cannot be removed: the
// netns tests run under it cannot create their namespace (tests/acquire/CMakeLists.txt checks
// that they fail under CI=true and are skipped loudly otherwise).
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>

#if defined(__x86_64__)
constexpr unsigned kArch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
constexpr unsigned kArch = AUDIT_ARCH_AARCH64;
#else
#error "no_namespaces: add this architecture's AUDIT_ARCH_* value"
#endif

namespace {

constexpr unsigned kNamespaceFlags = CLONE_NEWNS | CLONE_NEWUTS | CLONE_NEWIPC | CLONE_NEWUSER |
                                     CLONE_NEWPID | CLONE_NEWNET | CLONE_NEWCGROUP;

sock_filter stmt(unsigned short code, unsigned k) { return BPF_STMT(code, k); }
sock_filter jump(unsigned short code, unsigned k, unsigned char jt, unsigned char jf) {
  return BPF_JUMP(code, k, jt, jf);
}

bool installFilter() {
  const unsigned eperm = SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA);
  const unsigned enosys = SECCOMP_RET_ERRNO | (ENOSYS & SECCOMP_RET_DATA);
  // clone's flags are its first argument (the low 32 bits hold every CLONE_NEW* flag).
  const unsigned arg0 = offsetof(seccomp_data, args[0]);
  // Jump offsets count from the next instruction; the targets are named on the right.
  sock_filter prog[] = {
      stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch)),  // 0
      jump(BPF_JMP | BPF_JEQ | BPF_K, kArch, 1, 0),                  // 1: -> 3 | 2
      stmt(BPF_RET | BPF_K, SECCOMP_RET_KILL_PROCESS),               // 2: another ABI
      stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),    // 3
      jump(BPF_JMP | BPF_JEQ | BPF_K, SYS_unshare, 5, 0),            // 4: -> 10 | 5
      jump(BPF_JMP | BPF_JEQ | BPF_K, SYS_setns, 4, 0),              // 5: -> 10 | 6
      jump(BPF_JMP | BPF_JEQ | BPF_K, SYS_clone3, 5, 0),             // 6: -> 12 | 7
      jump(BPF_JMP | BPF_JEQ | BPF_K, SYS_clone, 0, 3),              // 7: -> 8 | 11
      stmt(BPF_LD | BPF_W | BPF_ABS, arg0),                          // 8: clone's flags
      jump(BPF_JMP | BPF_JSET | BPF_K, kNamespaceFlags, 0, 1),       // 9: -> 10 | 11
      stmt(BPF_RET | BPF_K, eperm),                                  // 10
      stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),                      // 11
      stmt(BPF_RET | BPF_K, enosys),                                 // 12
  };
  sock_fprog fprog{static_cast<unsigned short>(sizeof prog / sizeof prog[0]), prog};
  if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return false;
  return ::syscall(SYS_seccomp, SECCOMP_SET_MODE_FILTER, 0, &fprog) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: no_namespaces COMMAND [ARGS...]\n");
    return 2;
  }
  if (!installFilter()) {
    std::fprintf(stderr, "no_namespaces: cannot install the seccomp filter: %s\n",
                 std::strerror(errno));
    return 2;
  }
  // Self-test: the filter must refuse what it is meant to, else the run proves nothing.
  if (::unshare(CLONE_NEWNET) == 0 || errno != EPERM) {
    std::fprintf(stderr, "no_namespaces: unshare(CLONE_NEWNET) was not refused with EPERM\n");
    return 2;
  }
  if (::unshare(CLONE_NEWUSER | CLONE_NEWNET) == 0 || errno != EPERM) {
    std::fprintf(stderr, "no_namespaces: unshare(CLONE_NEWUSER) was not refused with EPERM\n");
    return 2;
  }
  ::execvp(argv[1], argv + 1);
  std::fprintf(stderr, "no_namespaces: cannot run %s: %s\n", argv[1], std::strerror(errno));
  return 127;
}
