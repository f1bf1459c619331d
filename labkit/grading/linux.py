"""The Linux kernel interfaces the grading sandbox confines itself with, by name.

Landlock (file and TCP rules, signal scoping), a seccomp filter that refuses sockets,
PID and network namespaces, capabilities, ``prctl`` process controls and cgroups
(memory and process-count limits of one exercise). Each function says what it could
do: it returns ``False``/``0``/``None`` where the kernel or the user's privileges do
not allow it, so that the grader can say what it could not enable. Everything here is
Linux-only; on other systems every function reports "not available".

The numbers are the kernel's ABI (``linux/landlock.h``, ``linux/seccomp.h``,
``linux/filter.h``, ``linux/audit.h``, ``linux/capability.h``, ``linux/prctl.h``,
``linux/sched.h`` and each architecture's system call table).
"""
from __future__ import annotations

import ctypes
import enum
import os
import signal
import struct
import sys
import time
from pathlib import Path

ARCH = os.uname().machine if hasattr(os, "uname") else ""

#: System call numbers of the calls used directly (libc has no wrapper for them), and
#: of the calls the seccomp filter refuses, per architecture.
SYSCALLS = {
    "x86_64": {"capset": 126, "socket": 41, "io_uring_setup": 425,
               "landlock_create_ruleset": 444, "landlock_add_rule": 445, "landlock_restrict_self": 446},
    "aarch64": {"capset": 91, "socket": 198, "io_uring_setup": 425,
                "landlock_create_ruleset": 444, "landlock_add_rule": 445, "landlock_restrict_self": 446},
}
#: ``AUDIT_ARCH_*``: the architecture a seccomp filter sees a system call made with.
AUDIT_ARCH = {"x86_64": 0xC000003E, "aarch64": 0xC00000B7}
#: x86_64 only: system calls of the x32 ABI carry this bit in their number.
X32_SYSCALL_BIT = 0x40000000

# prctl(2) options
PR_SET_PDEATHSIG = 1
PR_SET_SECCOMP = 22
PR_SET_CHILD_SUBREAPER = 36
PR_SET_NO_NEW_PRIVS = 38

# unshare(2) flags
CLONE_NEWPID = 0x20000000
CLONE_NEWNET = 0x40000000

#: capset(2) header version 3 (two 32-bit words per capability set).
LINUX_CAPABILITY_VERSION_3 = 0x20080522


class FsAccess(enum.IntFlag):
    """Landlock file-system access rights (``LANDLOCK_ACCESS_FS_*``)."""

    EXECUTE = 1 << 0
    WRITE_FILE = 1 << 1
    READ_FILE = 1 << 2
    READ_DIR = 1 << 3
    REMOVE_DIR = 1 << 4
    REMOVE_FILE = 1 << 5
    MAKE_CHAR = 1 << 6
    MAKE_DIR = 1 << 7
    MAKE_REG = 1 << 8
    MAKE_SOCK = 1 << 9
    MAKE_FIFO = 1 << 10
    MAKE_BLOCK = 1 << 11
    MAKE_SYM = 1 << 12
    REFER = 1 << 13  # ABI 2
    TRUNCATE = 1 << 14  # ABI 3


class NetAccess(enum.IntFlag):
    """Landlock network access rights (``LANDLOCK_ACCESS_NET_*``, ABI 4)."""

    BIND_TCP = 1 << 0
    CONNECT_TCP = 1 << 1


class Scope(enum.IntFlag):
    """Landlock scopes (``LANDLOCK_SCOPE_*``, ABI 6): IPC refused out of the domain."""

    ABSTRACT_UNIX_SOCKET = 1 << 0
    SIGNAL = 1 << 1


LANDLOCK_CREATE_RULESET_VERSION = 1 << 0
LANDLOCK_RULE_PATH_BENEATH = 1

#: What a file (not a directory) may be granted.
FILE_RIGHTS = FsAccess.EXECUTE | FsAccess.WRITE_FILE | FsAccess.READ_FILE | FsAccess.TRUNCATE
#: Reading (and executing) a tree.
READ = FsAccess.EXECUTE | FsAccess.READ_FILE | FsAccess.READ_DIR
#: Reading and writing a tree, no executing.
READ_WRITE = FsAccess(((1 << 15) - 1) & ~int(FsAccess.EXECUTE))


def _libc():
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    return libc


def _nr(name: str) -> int | None:
    return SYSCALLS.get(ARCH, {}).get(name) if sys.platform == "linux" else None


def _prctl(option: int, arg: int = 0) -> bool:
    if sys.platform != "linux":
        return False
    return _libc().prctl(option, ctypes.c_ulong(arg), 0, 0, 0) == 0


# --------------------------------------------------------------------------- Landlock
def landlock_abi() -> int:
    """The Landlock ABI version of this kernel; 0 if it has none."""
    nr = _nr("landlock_create_ruleset")
    if nr is None:
        return 0
    return max(0, int(_libc().syscall(nr, None, ctypes.c_size_t(0), ctypes.c_uint32(LANDLOCK_CREATE_RULESET_VERSION))))


def fs_rights(abi: int) -> FsAccess:
    """Every file-system right the kernel's Landlock ABI knows (all of them are restricted)."""
    rights = FsAccess((1 << 13) - 1)
    if abi >= 2:
        rights |= FsAccess.REFER
    if abi >= 3:
        rights |= FsAccess.TRUNCATE
    return rights


class _PathBeneath(ctypes.Structure):
    _pack_ = 1
    _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]


def landlock(rules: list[tuple[str, FsAccess]]) -> int:
    """Confine this thread (and what it starts) with Landlock: only ``rules``' paths
    with their rights (a rule on a folder covers everything below it), no TCP bind or
    connect (ABI >= 4), no signals or abstract Unix sockets out of the domain (ABI >= 6).

    Returns the ABI used, 0 if the kernel has no Landlock. Sets ``no_new_privs``.

    Raises
    ------
    OSError
        The kernel has Landlock but refused the ruleset (then nothing is confined).
    """
    abi = landlock_abi()
    if abi < 1:
        return 0
    libc = _libc()
    handled = fs_rights(abi)
    fields = [int(handled)]
    if abi >= 4:
        fields.append(int(NetAccess.BIND_TCP | NetAccess.CONNECT_TCP))
    if abi >= 6:
        fields.append(int(Scope.ABSTRACT_UNIX_SOCKET | Scope.SIGNAL))
    attr = (ctypes.c_uint64 * len(fields))(*fields)
    ruleset = libc.syscall(_nr("landlock_create_ruleset"), ctypes.byref(attr),
                           ctypes.c_size_t(ctypes.sizeof(attr)), ctypes.c_uint32(0))
    if ruleset < 0:
        raise OSError(ctypes.get_errno(), "landlock_create_ruleset")
    try:
        for path, rights in rules:
            fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            try:
                allowed = rights & handled
                if not os.path.isdir(path):
                    allowed &= FILE_RIGHTS
                rule = _PathBeneath(int(allowed), fd)
                if libc.syscall(_nr("landlock_add_rule"), ruleset, LANDLOCK_RULE_PATH_BENEATH,
                                ctypes.byref(rule), ctypes.c_uint32(0)) < 0:
                    raise OSError(ctypes.get_errno(), f"landlock_add_rule {path}")
            finally:
                os.close(fd)
        if not _prctl(PR_SET_NO_NEW_PRIVS, 1):
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS)")
        if libc.syscall(_nr("landlock_restrict_self"), ruleset, ctypes.c_uint32(0)) < 0:
            raise OSError(ctypes.get_errno(), "landlock_restrict_self")
    finally:
        os.close(ruleset)
    return abi


# --------------------------------------------------------------------------- seccomp
# classic BPF (linux/filter.h) as seccomp uses it: load a word of struct seccomp_data,
# compare, return a verdict
BPF_LD_W_ABS = 0x00 | 0x00 | 0x20
BPF_JMP_JEQ_K = 0x05 | 0x10 | 0x00
BPF_JMP_JGE_K = 0x05 | 0x30 | 0x00
BPF_RET_K = 0x06 | 0x00
SECCOMP_DATA_NR = 0  # offsetof(struct seccomp_data, nr)
SECCOMP_DATA_ARCH = 4  # offsetof(struct seccomp_data, arch)
SECCOMP_MODE_FILTER = 2
SECCOMP_RET_ALLOW = 0x7FFF0000
SECCOMP_RET_ERRNO = 0x00050000
EACCES = 13


def _bpf(code: int, k: int, jt: int = 0, jf: int = 0) -> bytes:
    return struct.pack("=HBBI", code, jt, jf, k)


def no_sockets() -> bool:
    """Install a seccomp filter on this thread (and what it starts): ``socket(2)`` and
    ``io_uring_setup(2)`` fail with EACCES, whatever the address family (so no UDP,
    TCP, raw, netlink or Unix-socket connections), as does every system call made
    through another architecture's ABI. True if installed. Needs ``no_new_privs``
    (set by :func:`landlock`) or is set here."""
    socket_nr, uring_nr, arch = _nr("socket"), _nr("io_uring_setup"), AUDIT_ARCH.get(ARCH)
    if socket_nr is None or arch is None:
        return False
    deny = SECCOMP_RET_ERRNO | EACCES
    refused = ([(BPF_JMP_JGE_K, X32_SYSCALL_BIT)] if ARCH == "x86_64" else []) \
        + [(BPF_JMP_JEQ_K, socket_nr), (BPF_JMP_JEQ_K, uring_nr)]
    prog = [_bpf(BPF_LD_W_ABS, SECCOMP_DATA_ARCH), _bpf(BPF_JMP_JEQ_K, arch, 1, 0), _bpf(BPF_RET_K, deny),
            _bpf(BPF_LD_W_ABS, SECCOMP_DATA_NR)]
    prog += [_bpf(op, k, len(refused) - i, 0) for i, (op, k) in enumerate(refused)]  # match: jump to deny
    prog += [_bpf(BPF_RET_K, SECCOMP_RET_ALLOW), _bpf(BPF_RET_K, deny)]
    code = b"".join(prog)
    buf = ctypes.create_string_buffer(code, len(code))

    class SockFprog(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]

    fprog = SockFprog(len(prog), ctypes.cast(buf, ctypes.c_void_p))
    libc = _libc()
    if not _prctl(PR_SET_NO_NEW_PRIVS, 1):
        return False
    return libc.prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, ctypes.byref(fprog), 0, 0) == 0


# --------------------------------------------------------------------------- processes
def drop_capabilities() -> bool:
    """As root: give up every capability of this thread (uid 0 stays, its privileges
    go), so the code that follows cannot raise its limits, override file permissions,
    leave its cgroup or signal other users' processes. True if dropped."""
    nr = _nr("capset")
    if nr is None or os.geteuid() != 0:
        return False
    header = (ctypes.c_uint32 * 2)(LINUX_CAPABILITY_VERSION_3, 0)  # 0: this thread
    data = (ctypes.c_uint32 * 6)()  # effective, permitted, inheritable (x 2 words): empty
    if _libc().syscall(nr, ctypes.byref(header), ctypes.byref(data)) != 0:
        raise OSError(ctypes.get_errno(), "capset")
    return True


def unshare(flags: int) -> bool:
    """``unshare(2)``: True if this process now creates its children in new namespaces
    (a PID namespace: the first child is its init, and when it ends the kernel ends
    every process in it; a network namespace: no interface but a loopback that is down)."""
    if sys.platform != "linux":
        return False
    return _libc().unshare(ctypes.c_int(flags)) == 0


def set_child_subreaper() -> bool:
    """Orphaned descendants of this process become its children (not init's), so that
    it can find and end them. True if set."""
    return _prctl(PR_SET_CHILD_SUBREAPER, 1)


def die_with_parent() -> bool:
    """This process gets SIGKILL when its parent ends. True if set (and the parent is alive)."""
    parent = os.getppid()
    return _prctl(PR_SET_PDEATHSIG, signal.SIGKILL) and os.getppid() == parent


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (from ``/proc``), children first."""
    parents = {}
    for entry in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", "rb") as f:
                    parents[int(entry)] = int(f.read().rsplit(b")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
    found, frontier = [], [pid]
    while frontier:
        frontier = [p for p, pp in parents.items() if pp in frontier and p not in found]
        found += frontier
    return found


def end_descendants(pid: int | None = None, rounds: int = 200) -> None:
    """SIGKILL every descendant of ``pid`` (default: this process) until none is left,
    reaping the ones that are this process's children."""
    pid = os.getpid() if pid is None else pid
    for _ in range(rounds):
        alive = descendants(pid)
        if not alive:
            return
        for p in alive:
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
        _reap()
        time.sleep(0.005)


def _reap() -> None:
    while True:
        try:
            done, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if done == 0:
            return


# --------------------------------------------------------------------------- cgroups
def _own_cgroups() -> dict:
    """controller ("memory", "pids"; "" for the unified v2 hierarchy) -> this process's
    cgroup folder in it."""
    try:
        lines = Path("/proc/self/cgroup").read_text().splitlines()
        mounts = Path("/proc/self/mountinfo").read_text().splitlines()
    except OSError:
        return {}
    points = {}
    for line in mounts:
        left, _, right = line.partition(" - ")
        fields, tail = left.split(), right.split()
        if len(fields) < 5 or len(tail) < 3:
            continue
        if tail[0] == "cgroup2":
            points.setdefault("", fields[4])
        elif tail[0] == "cgroup":
            for option in tail[2].split(","):
                if option in ("memory", "pids"):
                    points.setdefault(option, fields[4])
    found = {}
    for line in lines:
        _, controllers, path = line.split(":", 2)
        for name in (controllers.split(",") if controllers else [""]):
            if name in points:
                found[name] = Path(points[name]) / path.lstrip("/")
    return found


class Cgroup:
    """The cgroup of one exercise: its memory limit (all its processes together) and
    its process-count limit, in cgroup v1's memory and pids hierarchies or in the
    unified v2 one, made below the grader's own cgroups. :meth:`create` returns None
    where the grader may not make cgroups (usually: not root)."""

    def __init__(self, dirs: dict):
        self.dirs = dirs  # "memory"/"pids"/"" -> folder

    @classmethod
    def create(cls, name: str, memory_bytes: int, processes: int) -> Cgroup | None:
        own = _own_cgroups()
        v1 = "memory" in own and "pids" in own
        plan = {"memory": own.get("memory"), "pids": own.get("pids")} if v1 else {"": own.get("")}
        if any(p is None for p in plan.values()):
            return None
        made = cls({})
        try:
            for controller, parent in plan.items():
                folder = parent / name
                folder.mkdir()
                made.dirs[controller] = folder
            if v1:
                made._write("memory", "memory.limit_in_bytes", memory_bytes)
                if (made.dirs["memory"] / "memory.memsw.limit_in_bytes").exists():
                    made._write("memory", "memory.memsw.limit_in_bytes", memory_bytes)  # no swapping past it
                made._write("pids", "pids.max", processes)
            else:
                made._write("", "memory.max", memory_bytes)
                if (made.dirs[""] / "memory.swap.max").exists():
                    made._write("", "memory.swap.max", 0)
                made._write("", "pids.max", processes)
        except OSError:
            made.remove()
            return None
        return made

    def _write(self, controller: str, file: str, value) -> None:
        (self.dirs[controller] / file).write_text(str(value))

    @property
    def procs_files(self) -> list[str]:
        """The ``cgroup.procs`` files a process writes its pid into to join."""
        return [str(d / "cgroup.procs") for d in self.dirs.values()]

    def pids(self) -> set[int]:
        """The processes in the cgroup now."""
        found = set()
        for d in self.dirs.values():
            try:
                found |= {int(x) for x in (d / "cgroup.procs").read_text().split()}
            except (OSError, ValueError):
                pass
        return found

    def kill(self, rounds: int = 400) -> bool:
        """SIGKILL every process in the cgroup until it is empty; True if it is."""
        for _ in range(rounds):
            alive = self.pids()
            if not alive:
                return True
            for p in alive:
                try:
                    os.kill(p, signal.SIGKILL)
                except OSError:
                    pass
            time.sleep(0.005)
        return not self.pids()

    def oom_kills(self) -> int:
        """How many processes the kernel killed for exceeding the memory limit."""
        d = self.dirs.get("memory", self.dirs.get(""))
        for file in ("memory.oom_control", "memory.events"):
            try:
                for line in (d / file).read_text().splitlines():
                    key, _, value = line.partition(" ")
                    if key == "oom_kill":
                        return int(value)
            except (OSError, ValueError, TypeError):
                continue
        return 0

    def peak_bytes(self) -> int | None:
        """The most memory the exercise's processes held together (None if unknown)."""
        d = self.dirs.get("memory", self.dirs.get(""))
        for file in ("memory.max_usage_in_bytes", "memory.peak"):
            try:
                return int((d / file).read_text().split()[0])
            except (OSError, ValueError, IndexError, TypeError):
                continue
        return None

    def remove(self, wait_s: float = 5.0) -> None:
        """Remove the cgroup folders (after :meth:`kill`; a folder is busy while a
        process in it has not finished exiting)."""
        deadline = time.monotonic() + wait_s
        for d in list(self.dirs.values()):
            while True:
                try:
                    d.rmdir()
                    break
                except FileNotFoundError:
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        break
                    time.sleep(0.01)
