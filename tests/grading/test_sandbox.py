"""The sandbox child: its limits, environment, folder copy and confinement are in effect
while the student's code runs (asked from inside, by a cell)."""
import os

from labkit.grading import wire
from labkit.grading.sandbox import landlock_abi, run_exercise

PROBE = '''
import os, resource

def probe(outside):
    status = dict(line.split(":", 1) for line in open("/proc/self/status").read().splitlines() if ":" in line)
    try:
        open(outside, "w").write("escaped")
        wrote = True
    except OSError:
        wrote = False
    os.remove("notes.txt")
    return {"as": resource.getrlimit(resource.RLIMIT_AS), "fsize": resource.getrlimit(resource.RLIMIT_FSIZE),
            "env": sorted(os.environ), "home_is_cwd": os.environ["HOME"] == os.getcwd(), "cwd": os.getcwd(),
            "cap_eff": status["CapEff"].strip(), "uid": os.geteuid(), "wrote_outside": wrote}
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
    assert got["home_is_cwd"] and not got["cwd"].startswith(str(folder))
    assert (folder / "notes.txt").read_text() == "mine"  # the student's own folder is never touched
    assert not os.path.exists(got["cwd"])  # the copy is gone afterwards
    if got["uid"] == 0:
        assert int(got["cap_eff"], 16) == 0
    if landlock_abi():
        assert run["landlock"] == landlock_abi() and got["wrote_outside"] is False and not outside.exists()


def test_a_tripwire_reports_the_reference_even_if_the_student_catches_it():
    src = ("from labkit.robot import dh\n\ndef f(x):\n    try:\n        return dh.dh_transform(x, 0, 0, 0)\n"
           "    except BaseException:\n        return 'caught'\n")
    call = {"fn": "f", "var": None, "args": wire.encode((1.0,)), "kwargs": wire.encode({})}
    run = run_exercise(src, [call], exercise="00-trip", tripwires=["labkit.robot.dh:dh_transform"])
    case = run["cases"][0]
    assert case["ok"] and wire.decode(case["value"]) == "caught"
    assert case["reference"] == ["labkit.robot.dh:dh_transform"]
