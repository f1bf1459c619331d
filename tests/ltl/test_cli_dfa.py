"""`labkit dfa`: text, --json, --hoa; a bad formula prints the positioned error, exit 2."""
import json
import subprocess
import sys

from labkit.ltl import from_hoa


def labkit(*args):
    return subprocess.run([sys.executable, "-m", "labkit.cli", *args], capture_output=True, text=True)


def test_json_and_hoa():
    r = labkit("dfa", "E(meat@heat & salad@pers & X E meat@pers)", "--json")
    assert r.returncode == 0
    j = json.loads(r.stdout)
    assert (j["states"], j["edges"], j["initial"], j["accepting"]) == (3, 5, 0, [2])
    assert j["ap"] == ["meat@heat", "meat@pers", "salad@pers"]
    assert {"src": 1, "dst": 2, "guard": "meat@pers"} in j["transitions"]
    r = labkit("dfa", "E p0 & E p1 & E p2", "--hoa")
    assert r.returncode == 0 and from_hoa(r.stdout).n_edges == 27
    r = labkit("dfa", "a U b")
    assert r.returncode == 0 and "3 states, 5 edges" in r.stdout


def test_bad_formula_exits_2_with_a_caret():
    r = labkit("dfa", "F(a & )")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "position 6" in r.stderr and r.stderr.rstrip().endswith("^")
    r = labkit("dfa", "G a")
    assert r.returncode == 2 and "not co-safe" in r.stderr
