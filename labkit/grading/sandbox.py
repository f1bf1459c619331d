"""Run one exercise cell of an untrusted submission in a confined child process.

The grader calls :func:`run_exercise`. It starts a Python process running :func:`main`
with a scrubbed environment (``PATH``; ``HOME``/``TMPDIR`` = a fresh empty folder;
``LABKIT_FAST=1``, ``MPLBACKEND=Agg``, one BLAS thread, a fixed hash seed), in the
student's folder (a copy the grader made, which the exercise may read but not
change), in a new session and, where the grader may make cgroups, in a cgroup of its
own that caps the memory of all its processes together and their number. The request
(the cell's source, the calls, the references to tripwire) comes on stdin; results go
back on a pipe as lines ``<nonce> <JSON>``, never on stdout/stderr, which go to
size-capped files the grader only quotes in feedback.

Three processes, all of this module's code: the *keeper* joins the cgroup and, where it
may (as root), makes new PID and network namespaces; their first process, the *warden*
(otherwise the keeper itself, as a child subreaper), starts the *runner*, waits for it,
ends every process the exercise started and reports how the runner ended. The runner
confines itself before the student's code runs: resource limits (``RLIMIT_AS``,
``RLIMIT_CPU``, ``RLIMIT_FSIZE``, no core dumps; without a cgroup ``RLIMIT_NPROC``);
it imports the labkit modules the cell names and the references' modules, decodes
the call arguments, replaces each reference by a tripwire *in place* (the function's
code, or every method of a class, and the private helpers of its module it calls, so a
heap walk finds only tripwires); then Landlock
lets it read only the Python installation, site-packages (not labkit's source),
system libraries, labkit's assets and its folder, and write only its home folder
(``linux.landlock``); a seccomp filter refuses every socket; as root it gives up
every capability. It then executes the cell in a fresh namespace and makes each call.

The grader enforces the wall-clock limit, ends everything the exercise started,
reads at most ``MAX_RESULT_BYTES`` and takes only messages with the run's nonce whose
every field has the type and range it should (:func:`read_message`).
"""
from __future__ import annotations

import json
import os
import signal
import sys

MAX_RESULT_BYTES = 32 * 2**20
MAX_ERROR_CHARS = 4000
MODULE = "labkit.grading.sandbox"

#: Folders and files the runner may read besides Python's own paths (``sys.path``),
#: labkit's assets, its folder and its home: system libraries and the kernel's views.
SYSTEM_TREES = ("/usr", "/lib", "/lib64", "/lib32", "/bin", "/sbin", "/proc", "/sys")
SYSTEM_FILES = ("/etc/ld.so.cache", "/etc/localtime", "/etc/passwd", "/etc/group", "/etc/nsswitch.conf",
                "/dev/zero", "/dev/urandom", "/dev/random", "/dev/full")

USED: set = set()
"""The tripwired references called since the last report (filled by :func:`tripped`)."""


# =========================================================================== child side
class ReferenceCalled(BaseException):
    """Raised by a tripwire: the student's code called labkit's reference."""


class ConfinementError(Exception):
    """The runner could not confine itself as asked; no student code runs then."""


def tripped(spec: str):
    """What every tripwire does: record ``spec`` and raise."""
    USED.add(spec)
    raise ReferenceCalled(f"{spec} is labkit's reference implementation of this exercise")


def _send(fd: int, nonce: str, message: dict) -> None:
    data = f"{nonce} {json.dumps(message, separators=(',', ':'))}\n".encode()
    try:
        while data:
            data = data[os.write(fd, data):]
    except OSError:  # the grader stopped listening
        os._exit(0)


def _set_limits(limits: dict, processes: int | None) -> None:
    import resource

    def cap(which, value):  # soft = hard: the student's code cannot raise it again
        hard = resource.getrlimit(which)[1]
        value = int(value) if hard == resource.RLIM_INFINITY else min(int(value), hard)
        resource.setrlimit(which, (value, value))

    cap(resource.RLIMIT_AS, limits["memory_mb"] * 2**20)
    cap(resource.RLIMIT_CPU, limits["cpu_s"])
    cap(resource.RLIMIT_FSIZE, limits["output_mb"] * 2**20)
    cap(resource.RLIMIT_CORE, 0)
    if processes is not None and os.path.isdir("/proc"):  # no cgroup: the user's processes now plus these
        cap(resource.RLIMIT_NPROC, processes + _processes_of(os.getuid()))


def _processes_of(uid: int) -> int:
    """The threads of ``uid`` now (what ``RLIMIT_NPROC`` counts)."""
    count = 0
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if os.stat(f"/proc/{entry}").st_uid == uid:
                    count += len(os.listdir(f"/proc/{entry}/task"))
            except OSError:
                pass
    return count


def _tripwire_code(spec: str, freevars: tuple):
    """A code object that calls :func:`tripped`, with the free variables ``freevars``
    (a function's code can only be replaced by one with as many)."""
    lines = ["def _outer():", *(f"    {v} = None" for v in freevars),
             "    def tripwire(*args, **kwargs):",
             f"        {', '.join(freevars)}," if freevars else "        pass",
             f"        __import__('sys').modules[{MODULE!r}].tripped({spec!r})",
             "    return tripwire"]
    namespace = {}
    exec(compile("\n".join(lines), f"<tripwire {spec}>", "exec"), namespace)
    return namespace["_outer"]().__code__


def _disarm(obj, spec: str, seen: set) -> bool:
    """Turn ``obj`` into a tripwire in place: a function's code, a class's own methods
    (and an ``__init__`` if it has none), a wrapper's wrapped function. False if
    ``obj`` is none of these."""
    import functools
    import types

    if id(obj) in seen:
        return True
    seen.add(id(obj))
    wrapped = getattr(obj, "__wrapped__", None)
    if wrapped is not None:
        _disarm(wrapped, spec, seen)
    if isinstance(obj, types.FunctionType):
        obj.__code__ = _tripwire_code(spec, obj.__code__.co_freevars)
        return True
    if isinstance(obj, (staticmethod, classmethod)):
        return _disarm(obj.__func__, spec, seen)
    if isinstance(obj, property):
        for f in (obj.fget, obj.fset, obj.fdel):
            if f is not None:
                _disarm(f, spec, seen)
        return True
    if isinstance(obj, functools.partial):
        return _disarm(obj.func, spec, seen)
    if isinstance(obj, type):
        inside = obj.__qualname__ + "."
        for value in list(vars(obj).values()):  # what the class body defines, nothing it borrows
            func = getattr(value, "__func__", getattr(value, "fget", value))
            if getattr(func, "__qualname__", "").startswith(inside) or isinstance(value, property):
                _disarm(value, spec, seen)
        if "__init__" not in vars(obj):
            def __init__(self, *args, **kwargs):
                tripped(spec)
            obj.__init__ = __init__
        return True
    if hasattr(obj, "cache_clear") and wrapped is not None:  # functools.lru_cache
        obj.cache_clear()
        return True
    return False


def _private_helpers(obj, module) -> list:
    """The private functions of ``module`` (names starting with one ``_``) that ``obj``'s
    code names, and theirs, transitively: the rest of the reference, which a student
    could otherwise call instead of it (``semantics._sat`` for ``semantics.holds``)."""
    import types

    codes = [f.__code__ for f in [obj, *(vars(obj).values() if isinstance(obj, type) else ())]
             for f in [getattr(f, "__func__", getattr(f, "fget", f))] if isinstance(f, types.FunctionType)]
    found = []
    while codes:
        code = codes.pop()
        codes += [c for c in code.co_consts if isinstance(c, types.CodeType)]
        for name in code.co_names:
            helper = vars(module).get(name)
            if name.startswith("_") and not name.startswith("__") and isinstance(helper, types.FunctionType) \
                    and helper.__module__ == module.__name__ and helper not in found:
                found.append(helper)
                codes.append(helper.__code__)
    return found


def _tripwires(specs: list[str]) -> None:
    """Replace each reference ``module:qualname``, and its private helpers, by
    tripwires: in place where they can be (see :func:`_disarm`), otherwise under every
    name labkit holds them by."""
    import importlib

    for spec in specs:
        module, _, qualname = spec.partition(":")
        owner = importlib.import_module(module)
        *path, attr = qualname.split(".")
        for part in path:
            owner = getattr(owner, part)
        original = getattr(owner, attr)
        helpers = _private_helpers(original, sys.modules[module])
        for helper in helpers:
            _disarm(helper, spec, set())
        if _disarm(original, spec, set()):
            continue

        def wire(*args, __spec=spec, **kwargs):
            tripped(__spec)

        setattr(owner, attr, wire)
        for name, mod in list(sys.modules.items()):
            if name.split(".")[0] == "labkit" and mod is not None:
                for key, val in list(vars(mod).items()):
                    if val is original:
                        setattr(mod, key, wire)


def _within(path: str, folder: str) -> bool:
    return path == folder or path.startswith(folder.rstrip("/") + "/")


def _grant(tree: str, rights, forbidden: list[str], rules: list) -> None:
    """Rules that let the runner read ``tree`` except what lies in ``forbidden``: the
    tree whole if nothing forbidden is inside it, else its listing and, one by one, its
    entries (symbolic links skipped) with the same rule applied below."""
    from labkit.grading import linux

    if tree in forbidden:
        return
    inner = [f for f in forbidden if _within(f, tree) and f != tree]
    if not inner:
        rules.append((tree, rights))
        return
    rules.append((tree, linux.FsAccess.READ_DIR))
    try:
        entries = list(os.scandir(tree))
    except OSError:
        return
    for entry in entries:
        if entry.is_symlink() or entry.path in forbidden:
            continue
        if entry.is_dir(follow_symlinks=False):
            _grant(entry.path, rights, inner, rules)
        elif entry.is_file(follow_symlinks=False):
            rules.append((entry.path, rights & linux.FILE_RIGHTS))


def labkit_places() -> dict:
    """Where labkit is: ``secret``, the folders that must stay unreadable (its package,
    i.e. its source, and the checkout it is installed from, if any), and ``assets``."""
    import labkit
    from labkit.resources import asset, checkout

    secret = [os.path.dirname(os.path.realpath(labkit.__file__))]
    if checkout() is not None:  # an editable install: notebooks/, tests/, .git beside the source
        secret.append(str(checkout()))
    return {"secret": secret, "assets": [str(asset())] if asset().is_dir() else []}


def read_rules(work: str, home: str, forbidden=(), assets=()) -> list:
    """The Landlock rules of a runner: read the Python installation (``sys.path``, the
    venv and its base installation, the interpreter), the system trees, ``assets`` and
    ``work``; read and write ``home``; write ``/dev/null``. Nothing of ``forbidden``
    (labkit's source and checkout among them) is readable unless it is one of those
    places itself."""
    from labkit.grading import linux

    forbidden = sorted({os.path.realpath(f) for f in forbidden})
    rules = []
    python = [sys.prefix, sys.base_prefix]  # the venv and the installation it was made from
    trees = [p for p in [*sys.path, *python] if p and os.path.isdir(p)]
    trees += [p for p in SYSTEM_TREES if os.path.isdir(p)]
    for tree in dict.fromkeys(os.path.realpath(t) for t in trees):
        _grant(tree, linux.READ, forbidden, rules)
    files = [p for p in sys.path if p and os.path.isfile(p)] + list(SYSTEM_FILES) + [sys.executable]
    for f in dict.fromkeys(os.path.realpath(f) for f in files):
        if os.path.exists(f) and not any(_within(f, s) for s in forbidden):
            rules.append((f, linux.FsAccess.READ_FILE))
    rules += [(a, linux.READ) for a in assets]
    rules += [(work, linux.FsAccess.READ_FILE | linux.FsAccess.READ_DIR), (home, linux.READ_WRITE),
              (os.devnull, linux.FsAccess.READ_FILE | linux.FsAccess.WRITE_FILE | linux.FsAccess.TRUNCATE)]
    return rules


def _confine(request: dict) -> dict:
    """Landlock, the socket filter and the capabilities; what was enabled."""
    from labkit.grading import linux

    threads = len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else 1
    abi = 0
    if request["landlock"] and linux.landlock_abi():
        if threads != 1:  # Landlock and seccomp confine one thread and what it starts
            raise ConfinementError(f"the runner has {threads} threads before confining itself")
        abi = linux.landlock(read_rules(os.getcwd(), request["home"], request["forbidden"], request["assets"]))
    seccomp = linux.no_sockets() if request["landlock"] else False
    return {"landlock": abi, "seccomp": seccomp, "capabilities": linux.drop_capabilities()}


def _error_text(exc: BaseException) -> str:
    import traceback

    tb = exc.__traceback__
    while tb is not None and tb.tb_frame.f_code.co_filename == __file__:
        tb = tb.tb_next  # start at the student's code
    lines = traceback.format_exception(type(exc), exc, tb)
    return "".join(lines).rstrip()[-MAX_ERROR_CHARS:]


def _decoded(call: dict, wire) -> dict:
    out = dict(call)
    if call["fn"] is not None:
        if call.get("each") is not None:
            out["each"] = wire.decode(call["each"], imports=True)
        else:
            out["args"], out["kwargs"] = wire.decode(call["args"], True), wire.decode(call["kwargs"], True)
    return out


def _run(request: dict) -> None:
    """The runner: limits, imports, tripwires, confinement, then the cell and its calls."""
    import importlib
    import linecache

    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    fd, nonce = request["fd"], request["nonce"]
    state = request["state"]
    try:
        _set_limits(request["limits"], None if state["cgroup"] else request["limits"]["processes"])
        for name in request["preload"]:
            try:
                importlib.import_module(name)
            except Exception:  # the cell will meet the same error itself
                pass
        from labkit.grading import wire

        calls = [_decoded(call, wire) for call in request["calls"]]
        _tripwires(request["tripwires"])
        linecache.clearcache()  # no labkit source lines kept in memory
        state.update(_confine(request))
    except BaseException as exc:  # the grader's problem (a reference that does not import, ...)
        _send(fd, nonce, {"setup": _error_text(exc)})
        os._exit(3)
    _send(fd, nonce, {"ready": True, **state})

    import builtins

    filename = f"<exercise {request['exercise']}>"
    source = request["source"]
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    namespace = {"__name__": "__main__", "__builtins__": builtins}
    try:
        exec(compile(source, filename, "exec"), namespace)
    except BaseException as exc:  # the student's cell: anything, SystemExit included
        _send(fd, nonce, {"cell": False, "error": _error_text(exc), "reference": sorted(USED)})
        os._exit(0)
    _send(fd, nonce, {"cell": True, "error": None, "reference": sorted(USED)})
    for i, call in enumerate(calls):
        USED.clear()
        index = None
        try:
            if call["fn"] is not None:
                fn = namespace.get(call["fn"])
                if not callable(fn):
                    raise NameError(f"the exercise cell defines no function {call['fn']!r}")
                if call.get("each") is not None:
                    result = []
                    for k, args in enumerate(call["each"]):
                        index = k
                        result.append(fn(*args))
                    index = None
                else:
                    result = fn(*call["args"], **call["kwargs"])
            else:
                if call["var"] not in namespace:
                    raise NameError(f"the exercise cell defines no variable {call['var']!r}")
                result = namespace[call["var"]]
            try:
                payload = wire.encode(result)
            except BaseException as exc:
                raise TypeError(f"the returned value cannot be sent to the grader ({exc})") from None
            _send(fd, nonce, {"case": i, "ok": True, "value": payload, "reference": sorted(USED)})
        except BaseException as exc:
            _send(fd, nonce, {"case": i, "ok": False, "error": _error_text(exc), "index": index,
                              "mro": [c.__name__ for c in type(exc).__mro__], "reference": sorted(USED)})
    _send(fd, nonce, {"done": True})
    os._exit(0)


def _warden(request: dict, pid_namespace: bool) -> None:
    """Start the runner, wait for it, end what it left (unless the PID namespace does)
    and report how it ended."""
    from labkit.grading import linux

    runner = os.fork()
    if runner == 0:
        linux.die_with_parent()
        _run(request)

    def stop(*_):
        try:
            os.kill(runner, signal.SIGKILL)
        except OSError:
            pass
        if not pid_namespace:
            linux.end_descendants()
        os._exit(0)

    if not pid_namespace:  # as a PID namespace's init it needs no handler: SIGKILL ends it all
        signal.signal(signal.SIGTERM, stop)
    _, status, usage = os.wait4(runner, 0)
    if not pid_namespace:
        linux.end_descendants()
    _send(request["fd"], request["nonce"], {"ended": True, "code": os.waitstatus_to_exitcode(status),
                                            "cpu_s": round(usage.ru_utime + usage.ru_stime, 3)})
    os._exit(0)


def main() -> None:
    """The keeper: read the request, join the cgroup, make the namespaces, start the warden."""
    from labkit.grading import linux

    request = json.loads(sys.stdin.buffer.read().decode("utf-8"))
    os.close(0)
    linux.die_with_parent()
    joined = 0
    for procs in request["cgroup"]:
        try:
            with open(procs, "w") as f:
                f.write(str(os.getpid()))
            joined += 1
        except OSError:
            pass
    cgroup = bool(request["cgroup"]) and joined == len(request["cgroup"])
    spaces = request["namespaces"] and linux.unshare(linux.CLONE_NEWPID | linux.CLONE_NEWNET)
    request["state"] = {"pid_namespace": spaces, "net_namespace": spaces, "cgroup": cgroup}
    if not spaces:
        linux.set_child_subreaper()
        _warden(request, pid_namespace=False)
    init = os.fork()
    if init == 0:
        linux.die_with_parent()
        _warden(request, pid_namespace=True)

    def stop(*_):
        try:
            os.kill(init, signal.SIGKILL)  # the namespace's init: every process in it ends
            os.waitpid(init, 0)
        except OSError:  # it had ended already
            pass
        os._exit(0)

    signal.signal(signal.SIGTERM, stop)
    os.waitpid(init, 0)
    os._exit(0)


# =========================================================================== grader side
def _signal_name(number: int) -> str:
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


def _names(x) -> bool:
    return isinstance(x, list) and len(x) <= 64 and all(isinstance(s, str) and len(s) <= 300 for s in x)


def _flag(x) -> bool:
    return type(x) is bool


def _count(x) -> bool:
    return type(x) is int and 0 <= x <= 2**31


def _text(x) -> bool:
    return isinstance(x, str)


def _anything(x) -> bool:
    return True


#: Every message the child may send: its kind (the key that names it) -> {field: check}.
MESSAGES = {
    "ready": {"ready": lambda x: x is True, "landlock": _count, "seccomp": _flag, "capabilities": _flag,
              "pid_namespace": _flag, "net_namespace": _flag, "cgroup": _flag},
    "setup": {"setup": _text},
    "cell": {"cell": _flag, "error": lambda x: x is None or _text(x), "reference": _names},
    "case": {"case": _count, "ok": _flag, "reference": _names, "value": _anything, "error": _text,
             "index": lambda x: x is None or _count(x), "mro": _names},
    "done": {"done": lambda x: x is True},
    "ended": {"ended": lambda x: x is True, "code": lambda x: type(x) is int and -256 < x < 256,
              "cpu_s": lambda x: type(x) in (int, float) and 0 <= x < 1e9},
}
_OPTIONAL = {"case": {"value", "error", "index", "mro"}}


def read_message(payload: bytes, n_cases: int) -> tuple[str | None, dict | str]:
    """One message from the child (the text after the nonce): ``(kind, message)`` if
    it is JSON with exactly the fields of its kind, each of the right type and range;
    ``(None, why)`` otherwise. Never raises.

    >>> read_message(b'{"case": 0, "ok": true, "value": 9, "reference": []}', 1)[0]
    'case'
    >>> read_message(b'{"case": 0, "ok": true, "value": 9, "reference": 5}', 1)
    (None, 'case message: field reference has the wrong type or range')
    """
    try:
        msg = json.loads(payload)
    except (ValueError, RecursionError, MemoryError) as exc:
        return None, f"not JSON ({type(exc).__name__})"
    if not isinstance(msg, dict):
        return None, "not a JSON object"
    kind = next((k for k in MESSAGES if k in msg), None)
    if kind is None:
        return None, "a message of no known kind"
    fields = MESSAGES[kind]
    optional = _OPTIONAL.get(kind, set())
    unknown = set(msg) - set(fields)
    if unknown:
        return None, f"{kind} message: unknown fields"
    missing = set(fields) - optional - set(msg)
    if missing:
        return None, f"{kind} message: missing {', '.join(sorted(missing))}"
    for name, value in msg.items():
        if not fields[name](value):
            return None, f"{kind} message: field {name} has the wrong type or range"
    if kind == "case":
        if msg["case"] >= n_cases:
            return None, "case message: no such case"
        need = {"value"} if msg["ok"] else {"error", "index", "mro"}
        if set(msg) & optional != need:
            return None, "case message: the fields do not match ok"
    return kind, msg


def _take(out: dict, kind, msg) -> None:
    """Record a valid message; the first of each kind (and of each case) counts."""
    if kind == "ready" and not out["ready"]:
        out["ready"] = True
        out["confinement"] = {k: v for k, v in msg.items() if k != "ready"}
        out["landlock"] = msg["landlock"]
    elif kind == "setup" and out["setup"] is None:
        out["setup"] = msg["setup"][-MAX_ERROR_CHARS:]
    elif kind == "cell" and out["cell"] is None:
        out["cell"], out["cell_error"], out["cell_reference"] = msg["cell"], msg["error"], msg["reference"]
    elif kind == "case" and out["cases"][msg["case"]] is None:
        out["cases"][msg["case"]] = msg
    elif kind == "done":
        out["done"] = True
    elif kind == "ended" and out["ended"] is None:
        out["ended"] = msg


class _Inbox:
    """Cuts the pipe's bytes into lines and keeps those that start with the nonce."""

    def __init__(self, nonce: str):
        self.prefix = nonce.encode() + b" "
        self.parts: list = []

    def feed(self, chunk: bytes) -> list[bytes]:
        lines = []
        while True:
            end = chunk.find(b"\n")
            if end < 0:
                if chunk:
                    self.parts.append(chunk)
                return lines
            self.parts.append(chunk[:end])
            line, self.parts, chunk = b"".join(self.parts), [], chunk[end + 1:]
            if line.startswith(self.prefix):
                lines.append(line[len(self.prefix):])


def _stop(proc, cgroup, ended: bool) -> None:
    """End the keeper and every process the exercise started (``ended``: the warden
    said the runner ended, so the keeper is about to exit by itself)."""
    import subprocess

    if ended:
        try:
            proc.wait(1.0)
        except subprocess.TimeoutExpired:
            pass
    if proc.poll() is None:
        try:
            proc.send_signal(signal.SIGTERM)  # the keeper ends what the exercise started
            proc.wait(2.0)
        except (subprocess.TimeoutExpired, OSError):
            pass
    if cgroup is not None:
        cgroup.kill()
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


def _fate(out: dict, code: int | None, cgroup, limits: dict) -> str:
    """Why the runner ended before finishing, in words."""
    if cgroup is not None and cgroup.oom_kills():
        return (f"the exercise's processes needed more than the memory limit "
                f"({limits['memory_mb']} MiB for all of them together)")
    cpu = (out["ended"] or {}).get("cpu_s", 0)
    if code is not None and code < 0 and -code != signal.SIGKILL:
        name = _signal_name(-code)
        why = {"SIGXFSZ": " (output or file size limit)", "SIGXCPU": " (CPU time limit)",
               "SIGSEGV": " (crashed; maybe out of memory)"}.get(name, "")
        return f"the exercise's process was killed by {name}{why}"
    if code is not None and -code == signal.SIGKILL and cpu >= limits["cpu_s"] - 1:
        return f"the exercise's process was killed at its CPU time limit ({limits['cpu_s']} s)"
    return (f"the exercise's process ended (exit code {code}) before finishing "
            f"(os._exit, a crash or the memory limit?)")


def run_exercise(source: str, calls: list, *, exercise: str, tripwires=(), folder=None, preload=(),
                 forbidden=(), timeout: float = 60.0, memory_mb: int = 2048, output_mb: int = 8,
                 processes: int = 64, landlock: bool = True, namespaces: bool = True) -> dict:
    """Run one exercise cell and its calls in a confined child; what came back.

    Parameters
    ----------
    folder : the folder the exercise runs in and may read (not copied: grade a copy).
    preload : labkit modules to import before the runner confines itself (those the
        cell imports; after confinement labkit's source cannot be read).
    forbidden : folders that must stay unreadable even inside the readable trees (the
        hidden checks, the submissions, the reports, ...).
    memory_mb, processes : memory of all the exercise's processes together and their
        number (a cgroup; without one, memory per process and ``RLIMIT_NPROC``).

    Returns ``{"ready", "confinement", "landlock", "setup", "cell", "cell_error",
    "cell_reference", "cases": [message or None per call], "done", "ended", "fate",
    "stderr", "seconds", "rejected", "peak_mb"}`` where ``fate`` says why the child
    ended early (``None`` if it finished) and ``rejected`` counts messages refused.
    """
    import secrets
    import selectors
    import shutil
    import subprocess
    import tempfile
    import time

    from labkit.grading import linux

    tmp = tempfile.mkdtemp(prefix="labkit-exercise-")  # mode 0700
    out = {"ready": False, "confinement": {}, "landlock": 0, "setup": None, "cell": None, "cell_error": None,
           "cell_reference": [], "cases": [None] * len(calls), "done": False, "ended": None, "fate": None,
           "stderr": "", "seconds": 0.0, "rejected": 0, "peak_mb": None}
    cgroup = None
    try:
        home = os.path.join(tmp, "home")
        os.mkdir(home)
        work = os.path.realpath(folder) if folder is not None else home
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": home, "TMPDIR": home,
               "LABKIT_FAST": "1", "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
               "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "PYTHONHASHSEED": "0",
               "PYTHONDONTWRITEBYTECODE": "1", "PYTHONIOENCODING": "utf-8", "LANG": "C.UTF-8"}
        nonce = secrets.token_hex(16)
        places = labkit_places()
        limits = {"memory_mb": memory_mb, "output_mb": output_mb, "cpu_s": int(timeout) + 2,
                  "processes": processes}
        cgroup = linux.Cgroup.create(f"labkit-{nonce[:16]}", memory_mb * 2**20, processes)
        r, w = os.pipe()
        request = {"fd": w, "nonce": nonce, "exercise": exercise, "source": source, "calls": list(calls),
                   "tripwires": list(tripwires), "preload": list(preload), "landlock": landlock,
                   "namespaces": namespaces, "home": home,
                   "forbidden": [str(f) for f in forbidden] + places["secret"] + [os.path.dirname(tmp)],
                   "assets": places["assets"],
                   "cgroup": cgroup.procs_files if cgroup is not None else [], "limits": limits}
        t0 = time.monotonic()
        with open(os.path.join(tmp, "stdout"), "wb") as so, open(os.path.join(tmp, "stderr"), "wb") as se:
            proc = subprocess.Popen([sys.executable, "-s", "-P", "-c", f"from {MODULE} import main; main()"],
                                    stdin=subprocess.PIPE, stdout=so, stderr=se, cwd=work, env=env,
                                    pass_fds=(w,), start_new_session=True, close_fds=True)
        os.close(w)
        try:
            try:
                proc.stdin.write(json.dumps(request).encode())
                proc.stdin.close()
            except OSError:
                pass
            inbox, total, deadline = _Inbox(nonce), 0, t0 + timeout
            with selectors.DefaultSelector() as sel:
                sel.register(r, selectors.EVENT_READ)
                while out["ended"] is None:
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
                    for line in inbox.feed(chunk):
                        kind, msg = read_message(line, len(calls))
                        if kind is None:
                            out["rejected"] += 1
                        else:
                            _take(out, kind, msg)
        finally:
            _stop(proc, cgroup, out["ended"] is not None)
            os.close(r)
        out["seconds"] = time.monotonic() - t0
        code = out["ended"]["code"] if out["ended"] else proc.returncode
        if out["fate"] is None and not out["done"] and out["cell"] is not False:
            out["fate"] = _fate(out, code, cgroup, limits)
        if cgroup is not None:
            peak = cgroup.peak_bytes()
            out["peak_mb"] = None if peak is None else round(peak / 2**20, 1)
        out["stderr"] = _tail(os.path.join(tmp, "stderr")).replace(work, "<work>").replace(home, "<home>")
    finally:
        if cgroup is not None:
            cgroup.remove()
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def probe(landlock: bool = True) -> dict:
    """What the sandbox can enable on this machine, asked of a real runner:
    ``{"landlock", "seccomp", "capabilities", "pid_namespace", "net_namespace",
    "cgroup", "root"}`` (``landlock`` is the ABI, 0 for none)."""
    run = run_exercise("", [], exercise="probe", timeout=30.0, landlock=landlock)
    found = dict(run["confinement"]) if run["ready"] else {}
    if not found:
        raise RuntimeError(f"the grading sandbox does not start: {run['setup'] or run['fate']}\n{run['stderr']}")
    found["root"] = os.geteuid() == 0
    return found

