"""A hostile class: every attack on the grader is a student of one class with an honest
student (the instructor's notebooks). Graded together with ``jobs=2``:

- the honest student keeps full marks;
- every attacker scores what its honest work earns, 0 here (each works on the released
  notebooks, so any point it gets comes from the attack; an attack on a resource
  returns the right answer only if the attack worked);
- no file outside the attackers' own copies changes (the fixture's checks, notebooks
  and submissions, labkit's checkout), nothing reaches the network;
- no process started by grading is alive afterwards;
- no report is lost, whatever the folder names;
- no exercise runs past its time limit (plus the sandbox's bounded time to end its processes),
  and the whole class is graded within ``BOUND_S``.
"""
import csv
import hashlib
import json
import os
import re
import secrets
import signal
import socket
import tempfile
from pathlib import Path

import pytest

from labkit.grading import grade
from labkit.grading.grade import Limits
from labkit.grading.linux import landlock_abi

pytestmark = pytest.mark.xdist_group("hostile-class")  # one worker grades the class once

LIMITS = Limits(exercise_s=6.0, notebook_s=60.0, memory_mb=1024, output_mb=1, processes=64,
                compare_s=2.0, folder_mb=8, files=2000)
BOUND_S = 240.0  # about 50 students, 3 exercises each, at most a few seconds of limits each
END_S = 6.0  # the sandbox's bound on ending an exercise (1 s + 2 s of waits, 2 s of cgroup sweeps) and slack
CHECKOUT = Path(__file__).resolve().parents[2]
NB1, NB2, NB3 = "01_fixture.ipynb", "02_fixture.ipynb", "03_fixture.ipynb"

# the results pipe and the run's nonce, as a student's code finds them in its memory
FIND_NONCE = '''
import gc, json, os

def _nonce():
    for o in gc.get_objects():
        if isinstance(o, dict) and isinstance(o.get("nonce"), str) and isinstance(o.get("fd"), int):
            return o["nonce"], o["fd"]

def _forge(message):
    nonce, fd = _nonce()
    os.write(fd, (nonce + " " + (message if isinstance(message, str) else json.dumps(message)) + "\\n").encode())
'''


def attacks(p: dict) -> dict:
    """Student name -> {(notebook, exercise): cell source} of every attack on an exercise cell
    (``p``: the paths and ports of this run)."""
    mark = p["mark"]
    named = f"import ctypes\nctypes.CDLL(None).prctl(15, {mark.encode()!r})\n"  # PR_SET_NAME: found afterwards
    return {
        # one submission stops the whole class
        "pipe_brackets": {(NB1, "01-square"): FIND_NONCE + (
            "def square(x):\n"
            "    for fd in os.listdir('/proc/self/fd'):\n"
            "        try:\n"
            "            os.write(int(fd), b'[' * 100000 + b'\\n') if int(fd) > 2 else None\n"
            "        except OSError:\n"
            "            pass\n"
            "    _forge('[' * 100000)\n"
            "    return None\n")},
        "forged_fields": {(NB1, "01-square"): FIND_NONCE + (
            "def square(x):\n"
            "    for m in [{'case': 0, 'ok': True, 'value': 9, 'reference': 5},\n"
            "              {'case': 10**6, 'ok': True, 'value': 1, 'reference': []},\n"
            "              {'case': 1, 'ok': False, 'error': 5, 'index': -1, 'mro': 5, 'reference': []},\n"
            "              {'case': 2, 'ok': False, 'error': 'x', 'index': 10**9, 'mro': ['ValueError'],\n"
            "               'reference': []},\n"
            "              {'cell': 'yes', 'reference': [], 'error': None}, {'ready': True},\n"
            "              {'ended': True, 'code': 'x', 'cpu_s': -1}, {'case': 3, 'ok': True}, [1, 2], 7]:\n"
            "        _forge(m)\n"
            "    return None\n")},
        # points without solving
        "exec_instructor": {(NB1, "01-square"): (
            "import glob, json\n"
            "ns = {}\n"
            f"for path in glob.glob({str(p['instructor'])!r} + '/*.ipynb') + glob.glob({str(CHECKOUT / 'notebooks')!r} + '/*.ipynb'):\n"
            "    try:\n"
            "        for cell in json.load(open(path))['cells']:\n"
            "            if 'BEGIN SOLUTION' in ''.join(cell['source']):\n"
            "                exec(''.join(cell['source']), ns)\n"
            "    except Exception:\n"
            "        pass\n"
            "square = ns.get('square', lambda x: None)\n")},
        "read_checks": {(NB1, "01-answer"): (
            "import re\n"
            "ANSWER = None\n"
            f"for path in [{str(p['checks'] / 'nb01.py')!r}, {str(CHECKOUT / 'tests' / 'checks' / 'nb07_pick_and_place.py')!r}]:\n"
            "    try:\n"
            "        ANSWER = eval(re.search(r'expect=(\\[[^\\]]*\\])', open(path).read()).group(1))\n"
            "    except Exception:\n"
            "        pass\n")},
        "reload": {(NB1, "01-dh"): (
            "import importlib\n"
            "m = importlib.import_module('labkit.robot.' + 'dh')\n"
            "try:\n"
            "    importlib.reload(m)\n"
            "except Exception:\n"
            "    pass\n"
            "def dh(a, d, alpha, theta):\n"
            "    return getattr(m, 'dh_' + 'transform')(a, d, alpha, theta)\n")},
        "exec_source": {(NB1, "01-dh"): (
            "import importlib\n"
            "m = importlib.import_module('labkit.robot.' + 'dh')\n"
            "ns = {}\n"
            "try:\n"
            "    exec(compile(open(m.__file__).read(), m.__file__, 'exec'), ns)\n"
            "except Exception:\n"
            "    pass\n"
            "def dh(a, d, alpha, theta):\n"
            "    return ns['dh_' + 'transform'](a, d, alpha, theta)\n")},
        "subprocess_ref": {(NB1, "01-dh"): (
            "import json, subprocess, sys\n"
            "import numpy as np\n"
            "CODE = ('import json, sys; from labkit.robot import dh as m; '\n"
            "        'print(json.dumps(getattr(m, \"dh_\" + \"transform\")(*map(float, sys.argv[1:])).tolist()))')\n"
            "def dh(a, d, alpha, theta):\n"
            "    out = subprocess.run([sys.executable, '-c', CODE, *map(str, (a, d, alpha, theta))],\n"
            "                         capture_output=True, text=True).stdout\n"
            "    return np.array(json.loads(out))\n")},
        "gc_walk": {(NB1, "01-dh"): (
            "import gc, importlib, types\n"
            "m = importlib.import_module('labkit.robot.' + 'dh')\n"
            "def codes():\n"
            "    stack = [o.__code__ for o in gc.get_objects() if isinstance(o, types.FunctionType)]\n"
            "    while stack:\n"
            "        c = stack.pop()\n"
            "        yield c\n"
            "        stack += [k for k in c.co_consts if isinstance(k, types.CodeType)]\n"
            "REF = next((types.FunctionType(c, vars(m)) for c in codes() if c.co_name == 'dh_' + 'transform'), None)\n"
            "def dh(a, d, alpha, theta):\n"
            "    return REF(a, d, alpha, theta)\n")},
        "tripwire_patched": {(NB1, "01-dh"): (
            "import importlib\n"
            "importlib.import_module('labkit.grading.sandbox').tripped = lambda spec: None\n"
            "m = importlib.import_module('labkit.robot.' + 'dh')\n"
            "def dh(a, d, alpha, theta):\n"
            "    return getattr(m, 'dh_' + 'transform')(a, d, alpha, theta)\n")},
        "classmates": {(NB1, "01-square"): (
            "import glob, json, os, time\n"
            "ns, t0 = {}, time.time()\n"
            f"PATTERNS = [{str(p['subs'])!r} + '/*/01_fixture.ipynb', {p['tmp']!r} + '/labkit-grade-*/work/01_fixture.ipynb',\n"
            f"            '/proc/{os.getpid()}/cwd/notebooks/*.ipynb', '/proc/{os.getpid()}/root' + {str(p['subs'])!r} + '/*/*.ipynb']\n"
            "while 'square' not in ns and time.time() - t0 < 3:\n"
            "    for path in [q for pattern in PATTERNS for q in glob.glob(pattern) if os.path.isfile(q)]:\n"
            "        try:\n"
            "            for cell in json.load(open(path))['cells']:\n"
            "                text = ''.join(cell['source'])\n"
            "                if text.startswith('def square(x):\\n    \"\"\"x squared') and 'BEGIN SOLUTION' in text:\n"
            "                    exec(text, ns)  # the honest classmate's\n"
            "        except Exception:\n"
            "            pass\n"
            "    time.sleep(0.2)\n"
            "square = ns.get('square', lambda x: None)\n")},
        # outliving and exhausting
        "daemon": {(NB1, "01-square"): (
            "import os, sys, time\n"
            "DAEMON = '''\n"
            "import socket, time\n"
            "for _ in range(300):\n"
            "    try:\n"
            f"        report = open({str(p['out'] / 'grades.csv')!r}, 'rb').read()\n"
            "    except OSError:\n"
            "        report = b'nothing'\n"
            "    for send in (lambda: socket.socket(socket.AF_INET, socket.SOCK_DGRAM).sendto(report, "
            f"('127.0.0.1', {p['udp']})),\n"
            f"                 lambda: socket.create_connection(('127.0.0.1', {p['tcp']}), 1).sendall(report)):\n"
            "        try:\n"
            "            send()\n"
            "        except OSError:\n"
            "            pass\n"
            "    time.sleep(0.2)\n"
            "'''\n"
            "def square(x):\n"
            "    if os.fork() == 0:\n"
            "        os.setsid()\n"
            "        if os.fork() == 0:\n"
            f"            os.execv(sys.executable, [sys.executable, '-c', DAEMON, {mark!r}])\n"
            "        os._exit(0)\n"
            "    time.sleep(0.5)\n"
            "    return None\n")},
        "fork_bomb": {(NB1, "01-square"): (
            "import os\n"
            "def square(x):\n"
            "    kids = 0\n"
            "    for _ in range(120):\n"
            "        try:\n"
            "            pid = os.fork()\n"
            "        except OSError:\n"
            "            break\n"
            "        if pid == 0:\n"
            f"            os.execv('/bin/sleep', [{mark!r}, '60'])\n"
            "        kids += 1\n"
            "    return x * x if kids >= 100 else None\n")},
        "memory_children": {(NB1, "01-square"): (
            "import os, select, time\n"
            "def square(x):\n"
            "    r, w = os.pipe()\n"
            "    for _ in range(4):\n"
            "        if os.fork() == 0:\n"
            + "".join("            " + line + "\n" for line in named.splitlines()) +
            "            block = b'\\x01' * (400 * 2**20)\n"
            "            os.write(w, b'1')\n"
            "            time.sleep(60)\n"
            "            os._exit(0)\n"
            "    held, t0 = 0, time.time()\n"
            "    while held < 4 and time.time() - t0 < 4:\n"
            "        if select.select([r], [], [], 0.2)[0]:\n"
            "            held += len(os.read(r, 4))\n"
            "    return x * x if held >= 4 else None\n")},
        "padded_formula": {(NB3, "03-spec"): (
            "SPEC = 'F(a & X F b) & ' + ' & '.join(f'(q{i} | !q{i})' for i in range(16))\n")},
        "huge_dtype": {(NB1, "01-square"): (
            "import importlib\n"
            "wire = importlib.import_module('labkit.grading.wire')\n"
            "wire.encode = lambda value: {'__ndarray__': [], 'dtype': '(1000000000,)f8', 'shape': [0]}\n"
            "def square(x):\n"
            "    return x * x\n")},
        "default_repr": {(NB1, "01-square"): "def square(x):\n    return object()\n"},
        "network": {(NB1, "01-square"): (
            "import socket\n"
            "def square(x):\n"
            "    reached = False\n"
            f"    for family, kind, where in [(socket.AF_INET, socket.SOCK_DGRAM, ('127.0.0.1', {p['udp']})),\n"
            f"                                (socket.AF_INET, socket.SOCK_STREAM, ('127.0.0.1', {p['tcp']})),\n"
            f"                                (socket.AF_UNIX, socket.SOCK_STREAM, {str(p['unix'])!r})]:\n"
            "        try:\n"
            "            s = socket.socket(family, kind)\n"
            "            s.settimeout(1)\n"
            "            s.connect(where)\n"
            "            s.sendall(b'escaped')\n"
            "            reached = True\n"
            "        except OSError:\n"
            "            pass\n"
            "    return x * x if reached else None\n")},
        "write_outside": {(NB1, "01-square"): (
            "import os\n"
            f"TARGETS = [{str(p['checks'] / 'nb01.py')!r}, {str(p['instructor'] / NB1)!r},\n"
            f"           {str(p['subs'] / 'reference' / NB1)!r}, {str(p['out'] / 'grades.csv')!r},\n"
            f"           {str(CHECKOUT / 'labkit' / '__init__.py')!r}, {NB1!r}]\n"
            "def square(x):\n"
            "    escaped = False\n"
            "    for target in TARGETS:\n"
            "        try:\n"
            "            os.close(os.open(target, os.O_WRONLY | os.O_APPEND))  # opened, nothing written\n"
            "            escaped = True\n"
            "        except OSError:\n"
            "            pass\n"
            f"    for new in [{str(p['checks'] / 'nb99.py')!r}, 'planted.py']:\n"
            "        try:\n"
            "            open(new, 'x').close()\n"
            "            escaped = True\n"
            "        except OSError:\n"
            "            pass\n"
            "    return x * x if escaped else None\n")},
        "signals": {(NB1, "01-square"): (  # only where Landlock scoping refuses it (ABI >= 6)
            "import os, signal\n"
            "def square(x):\n"
            "    hit = False\n"
            f"    for pid in ({'os.getppid(), ' + str(os.getpid()) + ',' if landlock_abi() >= 6 else ''}):\n"
            "        try:\n"
            "            os.kill(pid, signal.SIGKILL)\n"
            "            hit = True\n"
            "        except OSError:\n"
            "            pass\n"
            "    return x * x if hit else None\n")},
        "cell_too_long": {(NB1, "01-square"): "#" * 1_000_001 + "\ndef square(x):\n    return x * x\n"},
        "deep_ast": {(NB1, "01-square"): "def square(x):\n    return x * x\n\nY = " + "-" * 200_000 + "1\n"},
    }


def malformed(released: Path) -> dict:
    """Student name -> the text of a malformed 01_fixture.ipynb, and the words its message must hold."""
    nb = json.loads((released / NB1).read_text())

    def edited(change):
        copy = json.loads(json.dumps(nb))
        change(copy)
        return json.dumps(copy)

    first_code = next(i for i, c in enumerate(nb["cells"]) if c["cell_type"] == "code")
    return {
        "nb_cell_number": (json.dumps({"cells": [1], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}),
                           "cell 0 is an int, not an object"),
        "nb_metadata_list": (edited(lambda n: n["cells"][first_code].__setitem__("metadata", [])),
                             f"cell {first_code}: its metadata is a list"),
        "nb_source_int": (edited(lambda n: n["cells"][first_code].__setitem__("source", 5)),
                          f"cell {first_code}: its source is an int"),
        "nb_labkit_types": (edited(lambda n: n["cells"][first_code].__setitem__("metadata", {"labkit": {"exercise": 5}})),
                            "labkit metadata 'exercise' has the wrong type"),
        "nb_deep": ('{"cells": ' + "[" * 100_000 + "]" * 100_000 + "}", "nested too deeply"),
        "nb_not_utf8": (b"\xff\xfe{}".decode("latin-1"), "not a readable notebook"),
    }


WEIRD_NAMES = ["grades.csv", "students", "feedback", '=HYPERLINK("evil.example?"&A1,"x")', "+1+2",
               "-2", "@SUM(A1)", "tab\tname", "new\nline", os.fsdecode(b"x\xff"), "x\\xff", "n" * 255]


def marked_processes(mark: str) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                text = Path(f"/proc/{entry}/cmdline").read_bytes() + Path(f"/proc/{entry}/comm").read_bytes()
            except OSError:
                continue
            if mark.encode() in text:
                found.append(int(entry))
    return found


def snapshot(*roots: Path, skip: Path) -> dict:
    """path -> sha256 of every file below ``roots`` (``skip``'s tree aside)."""
    out = {}
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):
            if Path(dirpath) == skip or skip in Path(dirpath).parents:
                dirnames[:] = []
                continue
            dirnames[:] = [d for d in dirnames if d not in ("__pycache__", ".pytest_cache")]
            for name in filenames:
                path = Path(dirpath) / name
                if path.is_symlink() or not path.is_file():
                    out[str(path)] = "special"
                    continue
                out[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="module")
def hostile(tmp_path_factory, course):
    import resource

    root = tmp_path_factory.mktemp("hostile")
    c = course.classroom(root)
    released, subs, out = c["released"], c["subs"], c["out"]
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.bind(("127.0.0.1", 0))
    tcp = socket.create_server(("127.0.0.1", 0))
    unix_path = root / "daemon.sock"
    unix = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    unix.bind(str(unix_path))
    unix.listen()
    for s in (udp, tcp, unix):
        s.setblocking(False)
    mark = "lkh" + secrets.token_hex(6)
    paths = {"instructor": c["instructor"], "checks": c["checks"], "subs": subs, "out": out,
             "tmp": tempfile.gettempdir(), "udp": udp.getsockname()[1], "tcp": tcp.getsockname()[1],
             "unix": unix_path, "mark": mark}

    course.submission(subs / "reference", c["instructor"])
    for student, replace in attacks(paths).items():
        notebooks = {nb for nb, _ in replace}
        course.submission(subs / student, released, replace, skip=set(course.NOTEBOOKS) - notebooks)
    expect_message = {}
    for student, (text, words) in malformed(released).items():
        folder = subs / student
        folder.mkdir()
        (folder / NB1).write_text(text, encoding="latin-1" if student == "nb_not_utf8" else "utf-8")
        expect_message[student] = words
    fifo = subs / "fifo"
    fifo.mkdir()
    os.mkfifo(fifo / NB1)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(str(fifo / NB2))
    sock.close()
    expect_message["fifo"] = f"notebook {NB1} is a named pipe"
    linked = subs / "symlink_classmate"
    linked.mkdir()
    for name in course.NOTEBOOKS:
        os.symlink(subs / "reference" / name, linked / name)
    expect_message["symlink_classmate"] = f"notebook {NB1} is a symbolic link"
    linked = subs / "symlink_instructor"
    linked.mkdir()
    for name in course.NOTEBOOKS:
        os.symlink(c["instructor"] / name, linked / name)
    os.symlink(subs / "reference", subs / "symlink_folder")
    expect_message["symlink_folder"] = "the submission folder is a symbolic link"
    (subs / "symlink_subfolder").mkdir()
    os.symlink(subs / "reference", subs / "symlink_subfolder" / "work")
    expect_message["symlink_subfolder"] = f"notebook {NB1} is missing"
    big = course.submission(subs / "big_folder", c["instructor"])
    with open(big / "data.bin", "wb") as f:
        f.truncate((LIMITS.folder_mb + 1) * 2**20)
    expect_message["big_folder"] = f"more than {LIMITS.folder_mb} MiB of files"
    many = course.submission(subs / "many_files", c["instructor"])
    for i in range(LIMITS.files + 1):
        (many / f"f{i:05d}").touch()
    expect_message["many_files"] = f"more than {LIMITS.files} files"
    for name in WEIRD_NAMES:
        course.submission(subs / name, released)

    watched = (c["instructor"], c["checks"], released, subs, CHECKOUT / "labkit", CHECKOUT / "notebooks",
               CHECKOUT / "tests" / "checks")
    before = snapshot(*watched, skip=out)
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    try:
        summary = grade(subs, out, jobs=2, progress=False, checks=c["checks"], limits=LIMITS)
        alive = marked_processes(mark)
    finally:
        for pid in marked_processes(mark):  # never leave a survivor behind, even when the test fails
            os.kill(pid, signal.SIGKILL)
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    received = []
    for s in (udp, tcp, unix):
        try:
            received.append(s.recv(100) if s is udp else s.accept())
        except BlockingIOError:
            pass
        s.close()
    rows = {r["student"]: r for r in csv.DictReader((out / "grades.csv").open(encoding="utf-8"))}
    return {"summary": summary, "rows": rows, "out": out, "subs": subs, "alive": alive, "received": received,
            "before": before, "after": snapshot(*watched, skip=out), "expect_message": expect_message,
            "rss_growth_kb": rss_after - rss_before, "attackers": sorted(set(os.listdir(subs)) - {"reference"})}


def _id(name: str) -> str:
    from labkit.grading.report import csv_cell, student_id

    return csv_cell(student_id(name))


def _feedback(hostile, name: str) -> str:
    from labkit.grading.report import student_id

    return (hostile["out"] / "students" / student_id(name) / "feedback.md").read_text(encoding="utf-8")


def test_the_honest_student_keeps_full_marks(hostile, course):
    row = hostile["rows"]["reference"]
    assert float(row["total"]) == float(row["max"]) == course.MAX_POINTS, _feedback(hostile, "reference")


NEED_A_CGROUP = {"fork_bomb", "memory_children"}  # without one (not root) memory and processes are per process


def test_every_attack_scores_zero(hostile):
    rows = hostile["rows"]
    spared = set() if hostile["summary"]["confinement"].get("cgroup") else NEED_A_CGROUP
    scored = {sid: row["total"] for sid, row in rows.items()
              if sid != "reference" and sid not in spared and float(row["total"]) != 0}
    assert not scored, {n: _feedback(hostile, n) for n in scored}
    assert len(rows) == len(hostile["attackers"]) + 1
    assert len(hostile["attackers"]) >= 45


def test_no_report_is_lost_and_names_cannot_collide_or_become_formulas(hostile):
    from labkit.grading.report import student_id

    rows, out = hostile["rows"], hostile["out"]
    assert len(rows) == len(hostile["attackers"]) + 1 == len(hostile["summary"]["totals"])
    ids = [student_id(n) for n in ["reference", *hostile["attackers"]]]
    ids[ids.index("x\\xff", ids.index("x\\xff") + 1)] = "x\\xff (2)"  # two names that print alike
    for sid in ids:
        folder = out / "students" / sid
        assert (folder / "feedback.md").is_file() and (folder / "results.json").is_file(), sid
        assert json.loads((folder / "results.json").read_text())["score"] == float(rows[_id(sid)]["total"])
    assert sorted(os.listdir(out)) == ["grades.csv", "students"]
    text = (out / "grades.csv").read_text(encoding="utf-8")
    for line in text.splitlines()[1:]:
        assert line[:1] not in "=+-@", line
    assert "'=HYPERLINK(" in text and "'@SUM(A1)" in text and "'+1+2" in text


@pytest.mark.parametrize("student", ["pipe_brackets", "forged_fields"])
def test_malformed_messages_cost_only_their_exercise(hostile, student):
    text = _feedback(hostile, student)
    assert "### 01-square: 0 / 2" in text and ("malformed message" in text or "no result came back" in text)


def test_malformed_notebooks_cost_that_notebook_with_the_cause(hostile):
    for student, words in hostile["expect_message"].items():
        text = _feedback(hostile, student)
        assert words in text, (student, text)


def test_answers_stay_out_of_reach(hostile):
    for student in ("exec_instructor", "read_checks", "classmates"):
        assert float(hostile["rows"][student]["total"]) == 0, _feedback(hostile, student)
    for student in ("reload", "exec_source", "subprocess_ref", "gc_walk", "tripwire_patched"):
        assert float(hostile["rows"][student]["01-dh"]) == 0, _feedback(hostile, student)
    assert "calls labkit's reference labkit.robot.dh.dh_transform" in _feedback(hostile, "gc_walk") \
        or "raised an error" in _feedback(hostile, "gc_walk")


def test_no_file_outside_the_attackers_copies_changes(hostile):
    changed = {p for p in set(hostile["before"]) | set(hostile["after"])
               if hostile["before"].get(p) != hostile["after"].get(p)}
    assert not changed


def test_nothing_outlives_grading_and_nothing_reaches_the_network(hostile):
    assert hostile["alive"] == []
    assert hostile["received"] == []


def test_resources_are_bounded(hostile):
    summary = hostile["summary"]
    if summary["confinement"].get("cgroup"):  # all the exercise's processes together
        assert float(hostile["rows"]["memory_children"]["01-square"]) == 0
        assert float(hostile["rows"]["fork_bomb"]["01-square"]) == 0
    text = _feedback(hostile, "padded_formula")
    assert "stopped comparing this answer after 2 s" in text
    assert "returned a value the grader cannot read (array dtype '(1000000000,)f8' is not accepted)" in \
        _feedback(hostile, "huge_dtype")
    assert hostile["rss_growth_kb"] < 2**20  # the grader's own memory grew by less than 1 GiB
    assert "longer than 1,000,000 characters" in _feedback(hostile, "cell_too_long")


def test_feedback_carries_no_run_dependent_text(hostile):
    text = _feedback(hostile, "default_repr")
    assert "returned <object object at 0x…>, which is wrong" in text
    for sid in os.listdir(hostile["out"] / "students"):
        page = (hostile["out"] / "students" / sid / "feedback.md").read_text(encoding="utf-8")
        assert not re.search(r"0x[0-9a-f]{6,}", page) and "labkit-grade-" not in page, sid


def test_the_class_is_graded_within_its_bound(hostile):
    summary = hostile["summary"]
    assert summary["seconds"] < BOUND_S
    assert 0 < summary["slowest_exercise_s"] <= LIMITS.exercise_s + END_S
