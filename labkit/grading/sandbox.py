"""Run one exercise cell of an untrusted submission in a confined child process.

The grader calls :func:`run_exercise`: it copies the student's folder to a fresh
temporary directory and starts ``python -m labkit.grading.sandbox`` there, in a new
session, with a scrubbed environment (``PATH``, ``HOME``/``TMPDIR`` = that copy,
``LABKIT_FAST=1``, ``MPLBACKEND=Agg``, one BLAS thread, a fixed hash seed). The
request (the cell's source, the calls to make, the references to tripwire) comes on
stdin; results go back as JSON lines, each with a per-run nonce, on a pipe the grader
opened (``fd``), never on stdout/stderr, which go to size-capped files the grader
only quotes in feedback.

The child (:func:`main`) confines itself before it runs the student's code:
``RLIMIT_AS`` (memory), ``RLIMIT_CPU``, ``RLIMIT_FSIZE`` (files and output),
``RLIMIT_CORE`` = 0; when started as root it gives up every capability; on Linux with
Landlock (kernel >= 5.13) it may write only below its copy of the folder (and
``/dev/null``), may not open TCP connections (ABI >= 4) and may not signal processes
outside itself (ABI >= 6). It replaces each tripwired reference function with one
that records the call and raises. It then executes the cell in a fresh namespace and
makes each call, reporting per call the returned value (wire-encoded) or the error.

The grader enforces the wall-clock limit, kills the whole session at the end, and
reads at most ``MAX_RESULT_BYTES`` from the pipe.
"""
from __future__ import annotations

import json
import os
import sys

MAX_RESULT_BYTES = 32 * 2**20


# =========================================================================== child side
class ReferenceCalled(BaseException):
    """Raised by a tripwire: the student's code called labkit's reference."""


def _send(fd: int, nonce: str, message: dict) -> None:
    data = (json.dumps({**message, "nonce": nonce}, separators=(",", ":")) + "\n").encode()
    while data:
        data = data[os.write(fd, data):]


def _set_limits(limits: dict) -> None:
    import resource

    def cap(which, value):  # soft = hard: the student's code cannot raise it again
        hard = resource.getrlimit(which)[1]
        value = int(value) if hard == resource.RLIM_INFINITY else min(int(value), hard)
        resource.setrlimit(which, (value, value))

    cap(resource.RLIMIT_AS, limits["memory_mb"] * 2**20)
    cap(resource.RLIMIT_CPU, limits["cpu_s"])
    cap(resource.RLIMIT_FSIZE, limits["output_mb"] * 2**20)
    cap(resource.RLIMIT_CORE, 0)


def drop_capabilities() -> bool:
    """As root: give up every capability (uid 0 stays, its privileges go), so the
    student's code cannot raise its limits, override file permissions or signal other
    users' processes. True if capabilities were dropped."""
    import ctypes
    import platform

    if os.geteuid() != 0 or sys.platform != "linux":
        return False
    nr = {"x86_64": 126, "aarch64": 91}.get(platform.machine())
    if nr is None:
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3, this process
    data = (ctypes.c_uint32 * 6)()  # effective, permitted, inheritable x 2: all empty
    if libc.syscall(nr, ctypes.byref(header), ctypes.byref(data)) != 0:
        raise OSError(ctypes.get_errno(), "capset")
    return True


def landlock_abi() -> int:
    """The Landlock ABI version of this kernel; 0 if it has none (no file confinement)."""
    import ctypes
    import platform

    if sys.platform != "linux" or platform.machine() not in ("x86_64", "aarch64"):
        return 0
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    return max(0, int(libc.syscall(444, None, ctypes.c_size_t(0), ctypes.c_uint32(1))))


def landlock(writable: list[str]) -> int:
    """Confine this process with Landlock: writes only below ``writable``, no TCP, no
    signals out of the domain. Returns the ABI version used, 0 if Landlock is missing."""
    import ctypes

    abi = landlock_abi()
    if abi < 1:
        return 0
    nr_create, nr_add, nr_restrict = 444, 445, 446  # the same on every architecture
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    write = (1 << 1) | (1 << 4) | (1 << 5) | (1 << 6) | (1 << 7) | (1 << 8) | (1 << 9) | (1 << 10) \
        | (1 << 11) | (1 << 12)
    if abi >= 2:
        write |= 1 << 13  # REFER
    if abi >= 3:
        write |= 1 << 14  # TRUNCATE
    fields = [write]
    if abi >= 4:
        fields.append((1 << 0) | (1 << 1))  # BIND_TCP | CONNECT_TCP
    if abi >= 6:
        fields.append((1 << 0) | (1 << 1))  # scoped: ABSTRACT_UNIX_SOCKET | SIGNAL
    attr = (ctypes.c_uint64 * len(fields))(*fields)
    ruleset = libc.syscall(nr_create, ctypes.byref(attr), ctypes.c_size_t(ctypes.sizeof(attr)),
                           ctypes.c_uint32(0))
    if ruleset < 0:
        return 0

    class PathBeneath(ctypes.Structure):
        _pack_ = 1
        _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]

    file_rights = (1 << 1) | ((1 << 14) if abi >= 3 else 0)
    try:
        for path in writable:
            fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            try:
                rights = write if os.path.isdir(path) else file_rights
                rule = PathBeneath(rights, fd)
                if libc.syscall(nr_add, ruleset, 1, ctypes.byref(rule), ctypes.c_uint32(0)) < 0:
                    raise OSError(ctypes.get_errno(), f"landlock_add_rule {path}")
            finally:
                os.close(fd)
        if libc.prctl(38, 1, 0, 0, 0) != 0:  # PR_SET_NO_NEW_PRIVS
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS)")
        if libc.syscall(nr_restrict, ruleset, ctypes.c_uint32(0)) < 0:
            raise OSError(ctypes.get_errno(), "landlock_restrict_self")
    finally:
        os.close(ruleset)
    return int(abi)


def _tripwires(specs: list[str], used: set) -> None:
    """Replace each reference ``module:qualname`` everywhere labkit holds it."""
    import importlib

    for spec in specs:
        module, _, qualname = spec.partition(":")
        owner = importlib.import_module(module)
        *path, attr = qualname.split(".")
        for part in path:
            owner = getattr(owner, part)
        original = getattr(owner, attr)

        def wire(*args, __spec=spec, **kwargs):
            used.add(__spec)
            raise ReferenceCalled(f"{__spec} is labkit's reference implementation of this exercise")

        setattr(owner, attr, wire)
        if not path:
            for name, mod in list(sys.modules.items()):
                if name.split(".")[0] == "labkit" and mod is not None:
                    for key, val in list(vars(mod).items()):
                        if val is original:
                            setattr(mod, key, wire)


def _error_text(exc: BaseException, limit: int = 30) -> str:
    import traceback

    tb = exc.__traceback__
    while tb is not None and tb.tb_frame.f_code.co_filename == __file__:
        tb = tb.tb_next  # start at the student's code
    lines = traceback.format_exception(type(exc), exc, tb)
    return "".join(lines).rstrip()[-4000:]


def main() -> None:
    """The child: read the request from stdin, confine, run the cell and the calls."""
    request = json.loads(sys.stdin.buffer.read().decode("utf-8"))
    os.close(0)
    fd, nonce = request["fd"], request["nonce"]
    _set_limits(request["limits"])
    used: set = set()
    try:
        _tripwires(request["tripwires"], used)
    except BaseException as exc:  # a reference that does not import: the grader's problem
        _send(fd, nonce, {"setup": _error_text(exc)})
        os._exit(3)
    abi = landlock([os.getcwd(), os.devnull]) if request.get("landlock", True) else 0
    drop_capabilities()
    _send(fd, nonce, {"ready": True, "landlock": abi})

    import builtins
    import linecache

    from labkit.grading import wire

    filename = f"<exercise {request['exercise']}>"
    source = request["source"]
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    namespace = {"__name__": "__main__", "__builtins__": builtins}
    try:
        exec(compile(source, filename, "exec"), namespace)
    except BaseException as exc:  # the student's cell: anything, SystemExit included
        _send(fd, nonce, {"cell": False, "error": _error_text(exc), "reference": sorted(used)})
        os._exit(0)
    _send(fd, nonce, {"cell": True, "reference": sorted(used)})
    for i, call in enumerate(request["calls"]):
        used.clear()
        index = None
        try:
            if call["fn"] is not None:
                fn = namespace.get(call["fn"])
                if not callable(fn):
                    raise NameError(f"the exercise cell defines no function {call['fn']!r}")
                if call.get("each") is not None:
                    result = []
                    for k, args in enumerate(wire.decode(call["each"])):
                        index = k
                        result.append(fn(*args))
                    index = None
                else:
                    result = fn(*wire.decode(call["args"]), **wire.decode(call["kwargs"]))
            else:
                if call["var"] not in namespace:
                    raise NameError(f"the exercise cell defines no variable {call['var']!r}")
                result = namespace[call["var"]]
            try:
                payload = wire.encode(result)
            except BaseException as exc:
                raise TypeError(f"the returned value cannot be sent to the grader ({exc})") from None
            _send(fd, nonce, {"case": i, "ok": True, "value": payload, "reference": sorted(used)})
        except BaseException as exc:
            _send(fd, nonce, {"case": i, "ok": False, "error": _error_text(exc), "index": index,
                              "mro": [c.__name__ for c in type(exc).__mro__], "reference": sorted(used)})
    _send(fd, nonce, {"done": True})
    os._exit(0)


# =========================================================================== grader side
def _signal_name(number: int) -> str:
    import signal

    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _tail(path, limit: int = 12, chars: int = 3000) -> str:
    try:
        with open(path, "rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - chars))
            text = f.read().decode("utf-8", "replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-limit:])


def _copy_folder(folder, work) -> None:
    import shutil

    shutil.copytree(folder, work, symlinks=True,
                    ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__", ".git"))


def run_exercise(source: str, calls: list, *, exercise: str, tripwires=(), folder=None,
                 timeout: float = 60.0, memory_mb: int = 2048, output_mb: int = 8,
                 landlock: bool = True) -> dict:
    """Run one exercise cell and its calls in a confined child; what came back.

    Returns ``{"ready", "landlock", "setup", "cell", "cases": [message or None per
    call], "done", "fate", "stderr", "seconds"}`` where ``fate`` says why the child
    ended early (``None`` if it finished): a timeout, an exit code or a signal.
    """
    import secrets
    import selectors
    import shutil
    import signal
    import subprocess
    import tempfile
    import time

    tmp = tempfile.mkdtemp(prefix="labkit-grade-")
    out = {"ready": False, "landlock": 0, "setup": None, "cell": None, "cell_error": None,
           "cell_reference": [], "cases": [None] * len(calls), "done": False, "fate": None,
           "stderr": "", "seconds": 0.0}
    try:
        work = os.path.join(tmp, "work")
        if folder is not None:
            _copy_folder(folder, work)
        else:
            os.mkdir(work)
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": work, "TMPDIR": work,
               "LABKIT_FAST": "1", "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
               "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "PYTHONHASHSEED": "0",
               "PYTHONDONTWRITEBYTECODE": "1", "PYTHONIOENCODING": "utf-8", "LANG": "C.UTF-8"}
        nonce = secrets.token_hex(16)
        r, w = os.pipe()
        request = {"fd": w, "nonce": nonce, "exercise": exercise, "source": source,
                   "calls": list(calls), "tripwires": list(tripwires), "landlock": landlock,
                   "limits": {"memory_mb": memory_mb, "output_mb": output_mb,
                              "cpu_s": int(timeout) + 2}}
        t0 = time.monotonic()
        with open(os.path.join(tmp, "stdout"), "wb") as so, open(os.path.join(tmp, "stderr"), "wb") as se:
            proc = subprocess.Popen([sys.executable, "-s", "-P", "-m", "labkit.grading.sandbox"],
                                    stdin=subprocess.PIPE, stdout=so, stderr=se, cwd=work, env=env,
                                    pass_fds=(w,), start_new_session=True, close_fds=True)
        os.close(w)
        try:
            try:
                proc.stdin.write(json.dumps(request).encode())
                proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass
            buffer, total, deadline = b"", 0, t0 + timeout
            with selectors.DefaultSelector() as sel:
                sel.register(r, selectors.EVENT_READ)
                while True:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        out["fate"] = f"timed out after {timeout:g} s"
                        break
                    if not sel.select(left):
                        continue
                    chunk = os.read(r, 1 << 16)
                    if not chunk:
                        break
                    total += len(chunk)
                    if total > MAX_RESULT_BYTES:
                        out["fate"] = f"sent more than {MAX_RESULT_BYTES >> 20} MB of results"
                        break
                    buffer += chunk
                    *lines, buffer = buffer.split(b"\n")
                    for line in lines:
                        _take(out, line, nonce)
                    if out["done"]:
                        break
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            proc.wait()
            os.close(r)
        out["seconds"] = time.monotonic() - t0
        if out["fate"] is None and not out["done"] and (out["cell"] is not False):
            code = proc.returncode
            if code is not None and code < 0 and -code != signal.SIGKILL:
                name = _signal_name(-code)
                why = {"SIGXFSZ": " (output or file size limit)", "SIGXCPU": " (CPU time limit)",
                       "SIGSEGV": " (crashed; maybe out of memory)"}.get(name, "")
                out["fate"] = f"the exercise's process was killed by {name}{why}"
            else:
                out["fate"] = (f"the exercise's process ended (exit code {code}) before finishing "
                               f"(os._exit, a crash or the memory limit?)")
        out["stderr"] = _tail(os.path.join(tmp, "stderr")).replace(work, "<work>")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def _take(out: dict, line: bytes, nonce: str) -> None:
    """Record one message of the child if it carries this run's nonce."""
    try:
        msg = json.loads(line)
    except ValueError:
        return
    if not isinstance(msg, dict) or msg.get("nonce") != nonce:
        return
    if "ready" in msg:
        out["ready"], out["landlock"] = True, int(msg.get("landlock") or 0)
    elif "setup" in msg:
        out["setup"] = str(msg["setup"])
    elif "cell" in msg and out["cell"] is None:
        out["cell"] = bool(msg["cell"])
        out["cell_error"] = msg.get("error")
        out["cell_reference"] = list(msg.get("reference") or [])
    elif "case" in msg:
        i = msg["case"]
        if isinstance(i, int) and 0 <= i < len(out["cases"]) and out["cases"][i] is None:
            out["cases"][i] = msg
    elif msg.get("done"):
        out["done"] = True


if __name__ == "__main__":
    main()
