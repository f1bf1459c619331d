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
