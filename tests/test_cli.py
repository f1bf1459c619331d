"""The CLI: a user error is one line on stderr, no traceback, exit code 2."""
import subprocess
import sys


def labkit(*args):
    return subprocess.run([sys.executable, "-m", "labkit.cli", *args], capture_output=True, text=True)


def test_unknown_figure_is_a_clean_error(tmp_path):
    r = labkit("render", "--out", str(tmp_path), "no-such-figure")
    assert r.returncode == 2
    assert r.stderr.startswith("labkit: error: unknown figure(s) no-such-figure")
    assert "Traceback" not in r.stderr


def test_unknown_benchmark_is_a_clean_error():
    r = labkit("bench", "no-such-bench")
    assert r.returncode == 2 and "unknown benchmark(s) no-such-bench" in r.stderr
    assert "Traceback" not in r.stderr
