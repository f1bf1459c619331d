"""The sandbox child: its limits, environment, folders and confinement are in effect
while the student's code runs (asked from inside, by a cell)."""
import os

from labkit.grading import wire
from labkit.grading.linux import landlock_abi
from labkit.grading.sandbox import run_exercise

PROBE = '''
import os, resource

def probe(outside):
    status = dict(line.split(":", 1) for line in open("/proc/self/status").read().splitlines() if ":" in line)
    def attempt(action):
        try:
            action()
            return True
        except OSError:
            return False
    home = os.environ["HOME"]
    return {"as": resource.getrlimit(resource.RLIMIT_AS), "fsize": resource.getrlimit(resource.RLIMIT_FSIZE),
            "env": sorted(os.environ), "home": home, "cwd": os.getcwd(), "read_own": open("notes.txt").read(),
            "cap_eff": status["CapEff"].strip(), "uid": os.geteuid(),
            "wrote_outside": attempt(lambda: open(outside, "w").write("escaped")),
            "removed_own": attempt(lambda: os.remove("notes.txt")),
            "wrote_home": attempt(lambda: open(os.path.join(home, "scratch.txt"), "w").write("ok")),
            "tmpdir_is_home": os.environ["TMPDIR"] == home}
'''


def test_limits_environment_copy_and_confinement(tmp_path):
    folder = tmp_path / "student"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    outside = tmp_path / "outside.txt"
    call = {"fn": "probe", "var": None, "args": wire.encode((str(outside),)), "kwargs": wire.encode({})}
    run = run_exercise(PROBE, [call], exercise="00-probe", folder=folder, memory_mb=900, output_mb=3, timeout=20)
    assert run["done"] and run["cases"][0]["ok"], run
    got = wire.decode(run["cases"][0]["value"])
    assert got["as"] == (900 * 2**20,) * 2 and got["fsize"] == (3 * 2**20,) * 2
    assert set(got["env"]) <= {"PATH", "HOME", "TMPDIR", "LABKIT_FAST", "MPLBACKEND", "OMP_NUM_THREADS",
                               "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "PYTHONHASHSEED",
                               "PYTHONDONTWRITEBYTECODE", "PYTHONIOENCODING", "LANG", "LC_CTYPE"}
    assert got["cwd"] == os.path.realpath(folder) and got["read_own"] == "mine" and got["tmpdir_is_home"]
    assert got["wrote_home"] and not os.path.exists(got["home"])  # a fresh home, gone afterwards
    if got["uid"] == 0:
        assert int(got["cap_eff"], 16) == 0
    if landlock_abi():  # the folder is read-only to the exercise, everything else out of reach
        assert run["landlock"] == landlock_abi() and got["wrote_outside"] is False and not outside.exists()
        assert got["removed_own"] is False and (folder / "notes.txt").read_text() == "mine"


def test_a_tripwire_reports_the_reference_even_if_the_student_catches_it():
    src = ("from labkit.robot import dh\n\ndef f(x):\n    try:\n        return dh.dh_transform(x, 0, 0, 0)\n"
           "    except BaseException:\n        return 'caught'\n")
    call = {"fn": "f", "var": None, "args": wire.encode((1.0,)), "kwargs": wire.encode({})}
    run = run_exercise(src, [call], exercise="00-trip", tripwires=["labkit.robot.dh:dh_transform"])
    case = run["cases"][0]
    assert case["ok"] and wire.decode(case["value"]) == "caught"
    assert case["reference"] == ["labkit.robot.dh:dh_transform"]


def _run_value(src, var, **kwargs):
    call = {"fn": None, "var": var, "args": wire.encode(()), "kwargs": wire.encode({})}
    run = run_exercise(src, [call], exercise="00-probe", **kwargs)
    assert run["done"] and run["cases"][0]["ok"], run
    return wire.decode(run["cases"][0]["value"]), run["cell_reference"] + run["cases"][0]["reference"]


HEAP_WALK = '''
import gc, importlib, types
product = importlib.import_module("labkit.planning.product")
classes = [o for o in gc.get_objects() if isinstance(o, type) and o.__name__ == "Product"]
names = {n for c in classes for n, v in vars(c).items() if isinstance(v, types.FunctionType)}
def codes():
    stack = [o.__code__ for o in gc.get_objects() if isinstance(o, types.FunctionType)]
    while stack:
        c = stack.pop()
        yield c
        stack += [k for k in c.co_consts if isinstance(k, types.CodeType)]
originals = sorted({c.co_name for c in codes() if c.co_name in names and c.co_filename == product.__file__})
outcomes = []
for attempt in (lambda: product.Product(None, None), lambda: object.__new__(classes[0]).successors(None),
                lambda: classes[0].heuristic(object.__new__(classes[0]))):
    try:
        attempt()
        outcomes.append("ran")
    except BaseException as exc:
        outcomes.append(type(exc).__name__)
RESULT = {"classes": len(classes), "originals": originals, "outcomes": outcomes}
'''


def test_a_class_reference_is_a_tripwire_in_place_so_a_heap_walk_finds_only_tripwires():
    got, used = _run_value(HEAP_WALK, "RESULT", tripwires=["labkit.planning.product:Product"],
                           preload=["labkit.planning.product"])
    assert got["classes"] == 1 and got["originals"] == []  # one class, none of its methods' code left
    assert got["outcomes"] == ["ReferenceCalled"] * 3 and used == ["labkit.planning.product:Product"]


READS = '''
import glob, os, labkit, numpy
def readable(path):
    try:
        with open(path, "rb") as f:
            f.read(1)
        return True
    except OSError:
        return False
ROOT = os.path.dirname(os.path.dirname(labkit.__file__))
RESULT = {p: readable(p) for p in [labkit.__file__, os.path.join(ROOT, "README.md"), numpy.__file__, os.__file__,
                                   "notes.txt", FORBIDDEN, os.path.join(ROOT, "assets", "scenes", "assistive.toml")]}
RESULT["notebooks listed"] = len(glob.glob(os.path.join(ROOT, "notebooks", "*.ipynb")))
RESULT["checks listed"] = len(glob.glob(os.path.join(ROOT, "tests", "checks", "*.py")))
'''


def test_reads_are_confined_to_python_its_packages_labkits_assets_and_the_folder(tmp_path):
    import labkit

    if not landlock_abi():
        return  # nothing to confine with; the grader says so at start (test_grade checks the warning)
    folder, secret = tmp_path / "student", tmp_path / "secret"
    folder.mkdir()
    secret.mkdir()
    (folder / "notes.txt").write_text("mine")
    (secret / "answers.txt").write_text("42")
    src = f"FORBIDDEN = {str(secret / 'answers.txt')!r}\n" + READS
    got, _ = _run_value(src, "RESULT", folder=folder, forbidden=[secret])
    root = os.path.dirname(os.path.dirname(labkit.__file__))
    assert got.pop("notebooks listed") == 0 and got.pop("checks listed") == 0
    assert got == {labkit.__file__: False, os.path.join(root, "README.md"): False,
                   __import__("numpy").__file__: True, os.__file__: True, "notes.txt": True,
                   str(secret / "answers.txt"): False,
                   os.path.join(root, "assets", "scenes", "assistive.toml"): True}


def test_a_tree_with_a_forbidden_folder_inside_is_granted_entry_by_entry(tmp_path):
    from labkit.grading import linux
    from labkit.grading.sandbox import _grant

    site = tmp_path / "site-packages"
    for d in ("labkit", "numpy", "deep/labkit_assets"):
        (site / d).mkdir(parents=True)
    (site / "six.py").write_text("")
    os.symlink("/etc", site / "link")
    rules = []
    _grant(str(site), linux.READ, [str(site / "labkit")], rules)
    granted = {p: r for p, r in rules}
    assert granted[str(site)] == linux.FsAccess.READ_DIR  # listed, not read
    assert granted[str(site / "numpy")] == linux.READ and granted[str(site / "deep")] == linux.READ
    assert granted[str(site / "six.py")] == linux.READ & linux.FILE_RIGHTS
    assert str(site / "labkit") not in granted and str(site / "link") not in granted


def test_the_read_rules_never_cover_labkits_source_or_checkout(tmp_path):
    import sys

    import labkit
    from labkit.grading.sandbox import labkit_places, read_rules

    package = os.path.dirname(os.path.realpath(labkit.__file__))
    checkout = os.path.dirname(package)
    places = labkit_places()
    assert package in places["secret"] and os.path.join(checkout, "assets") in places["assets"]
    allowed_inside = [os.path.join(checkout, "assets"), os.path.realpath(sys.prefix)]
    for path, _ in read_rules(str(tmp_path), str(tmp_path), places["secret"], places["assets"]):
        for secret in (package, checkout):
            if path == secret or path.startswith(secret + "/"):
                assert any(path == a or path.startswith(a + "/") for a in allowed_inside), path


def test_messages_are_checked_for_their_fields_before_use():
    from labkit.grading.sandbox import read_message

    good = {"case": 1, "ok": False, "error": "boom", "index": None, "mro": ["ValueError"], "reference": []}
    assert read_message(__import__("json").dumps(good).encode(), 2) == ("case", good)
    bad = [b"[" * 100_000, b"not json", b"[1, 2]", b'{"hello": 1}',
           b'{"case": 0, "ok": true, "value": 9, "reference": 5}',
           b'{"case": 5, "ok": true, "value": 9, "reference": []}',
           b'{"case": -1, "ok": true, "value": 9, "reference": []}',
           b'{"case": 0, "ok": true, "reference": []}',
           b'{"case": 0, "ok": false, "error": 5, "index": null, "mro": [], "reference": []}',
           b'{"case": 0, "ok": true, "value": 1, "error": "x", "reference": []}',
           b'{"cell": "yes", "error": null, "reference": []}', b'{"ready": true}',
           b'{"ended": true, "code": "x", "cpu_s": 0}', b'{"done": true, "extra": 1}']
    for payload in bad:
        kind, why = read_message(payload, 2)
        assert kind is None and isinstance(why, str), payload[:60]


def test_the_private_helpers_of_a_reference_are_tripwires_too():
    src = ('import importlib\nsem = importlib.import_module("labkit.ltl.semantics")\n'
           'def holds_at(formula, word, i):\n    return sem._sat(formula, i, [frozenset(x) for x in word], {})\n')
    from labkit.ltl import parse

    call = {"fn": "holds_at", "var": None, "kwargs": wire.encode({}),
            "args": wire.encode((parse("F(a & X b)"), [frozenset({"a"}), frozenset({"b"})], 0))}
    run = run_exercise(src, [call], exercise="01-semantics", tripwires=["labkit.ltl.semantics:holds"],
                       preload=["labkit.ltl.semantics"])
    case = run["cases"][0]
    assert not case["ok"] and case["mro"][0] == "ReferenceCalled"
    assert case["reference"] == ["labkit.ltl.semantics:holds"]
