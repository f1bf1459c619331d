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


def test_a_reader_that_leaves_early_is_not_a_traceback():
    r = subprocess.run(f"{sys.executable} -m labkit.cli dfa 'F p1 & F p2 & F p3 & F p4 & F p5 & F p6 & F p7 & F p8' | head -1",
                       shell=True, capture_output=True, text=True)
    assert r.stdout.startswith("DFA of")
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr, r.stderr
