"""Every documented option of every command: the README's command table is the parser's,
and each option (each choice of a choice option) is run once here."""
import argparse
import json
import re
import shutil
from pathlib import Path

import pytest

from labkit.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def parser_options() -> dict:
    """command -> {option: choices (tuple) or None} of the argument parser."""
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    out = {}
    for name, parser in sub.choices.items():
        out[name] = {opt: (tuple(a.choices) if a.choices else None)
                     for a in parser._actions for opt in a.option_strings if opt.startswith("--") and opt != "--help"}
    return out


def readme_options() -> dict:
    """command -> {option: choices or None} of the README's command-line table."""
    text = (ROOT / "README.md").read_text()
    out = {}
    for cell in re.findall(r"^\| (`labkit .*?) \|", text, flags=re.M):
        for usage in re.findall(r"`(labkit [^`]*)`", cell):
            usage = usage.replace("\\|", "|")
            command = usage.split()[1]
            options = out.setdefault(command, {})
            for opt, choices in re.findall(r"(--[\w-]+)(?:\s+([\w-]+(?:\|[\w-]+)+))?", usage):
                options[opt] = tuple(choices.split("|")) if choices else None
    return out


def test_the_readme_documents_every_command_option_and_choice():
    documented, actual = readme_options(), parser_options()
    assert set(documented) == set(actual)
    for command, options in actual.items():
        assert set(documented[command]) == set(options), command
        for opt, choices in options.items():
            if choices is not None:
                assert set(documented[command][opt] or ()) == set(choices), (command, opt)


@pytest.fixture(scope="module")
def one_notebook(tmp_path_factory):
    """A course of one quick notebook, for ``labkit book``."""
    root = tmp_path_factory.mktemp("course")
    shutil.copy(ROOT / "notebooks" / "01_ltl_semantics.ipynb", root)
    return root


@pytest.fixture(scope="module")
def submissions(tmp_path_factory):
    root = tmp_path_factory.mktemp("class")
    (root / "alice").mkdir()
    shutil.copy(ROOT / "notebooks" / "01_ltl_semantics.ipynb", root / "alice")
    return root


#: One invocation per option (and per choice): (argv, exit code). {tmp} is a fresh folder,
#: {class} a class of one student, {notebooks} the course notebooks, {one_notebook} a course
#: of one notebook, {video} a file in a fresh folder.
EXAMPLES = [
    (["dfa", "E(meat@heat & X E meat@pers)"], 0),
    (["dfa", "E(meat@heat & X E meat@pers)", "--json"], 0),
    (["dfa", "E p0 & E p1", "--hoa"], 0),
    (["dfa", "E(meat@heat & X E meat@pers)", "--scene", "{scene}"], 0),
    (["plan", "--task", "task1", "--method", "explicit", "--json"], 0),
    (["plan", "--task", "E meat@heat", "--method", "onthefly", "--scene", "{scene}"], 0),
    (["plan", "--task", "E meat@heat", "--cost", "unit"], 0),
    (["plan", "--task", "E meat@heat", "--cost", "metric"], 0),
    (["plan", "--task", "E meat@heat", "--heuristic", "dfa"], 0),
    (["plan", "--task", "E meat@heat", "--heuristic", "distance"], 0),
    (["plan", "--task", "E meat@heat", "--heuristic", "none"], 0),
    (["plan", "--task", "E(meat@heat & meat@pers)"], 1),
    (["plan", "--task", "task2", "--heuristic", "none", "--max-nodes", "300"], 2),
    (["plan", "--task", "task1", "--timeout", "30", "--max-nodes", "100000", "--json"], 0),
    (["run", "--task", "E pen@pen", "--out", "{tmp}", "--max-nodes", "1000", "--timeout", "30"], 0),
    (["run", "--task", "E pen@pen", "--out", "{tmp}", "--gif", "--displace", "book:0.01,0@0", "--json",
      "--scene", "{scene}"], 0),
    (["run", "--task", "E pen@pen", "--out", "{tmp}", "--video", "{video}", "--size", "64x48"], 0),
    (["run", "--task", "E meat@heat", "--out", "{tmp}", "--move", "meat:heat@100"], 0),
    (["render", "--out", "{tmp}", "dfa_phi1", "--json"], 0),
    (["render", "--out", "{tmp}", "dfa_phi1", "--format", "png", "--dpi", "72"], 0),
    (["render", "--out", "{tmp}", "dfa_phi1", "--format", "svg"], 0),
    (["render", "--out", "{tmp}", "sim_scene_top", "--format", "pdf"], 0),
    (["render", "--list", "--json"], 0),
    (["book", "--out", "{tmp}", "--notebooks", "{one_notebook}"], 0),
    (["book", "--out", "{tmp}", "--notebooks", "{one_notebook}", "--student", "--json"], 0),
    (["bench", "--quick", "--json", "dfa"], 0),
    (["demo", "--out", "{tmp}"], 0),
    (["release", "{notebooks}", "--out", "{tmp}"], 0),
    (["student-edition", "--out", "{tmp}", "--notebooks", "{notebooks}", "--json"], 0),
    (["grade", "{class}", "--out", "{tmp}", "--jobs", "2", "--json"], 0),
    (["course", "check", "--notebooks", "{notebooks}", "--checks", "{checks}"], 0),
    (["gradescope", "--out", "{zip}", "--checks", "{checks}", "--json"], 0),
]


def test_every_option_and_choice_is_exercised():
    used = {}
    for argv, _ in EXAMPLES:
        opts = used.setdefault(argv[0], {})
        for i, word in enumerate(argv):
            if word.startswith("--"):
                opts.setdefault(word, set()).add(argv[i + 1] if i + 1 < len(argv) else None)
    for command, options in parser_options().items():
        assert command in used, f"no example runs `labkit {command}`"
        for opt, choices in options.items():
            assert opt in used[command], f"no example runs `labkit {command} {opt}`"
            if choices is not None:
                assert set(choices) <= used[command][opt], (command, opt)


@pytest.mark.parametrize("argv, code", EXAMPLES, ids=[" ".join(a[:3]) for a, _ in EXAMPLES])
def test_every_example_runs(argv, code, tmp_path, submissions, one_notebook, capsys):
    fill = {"{tmp}": str(tmp_path / "out"), "{class}": str(submissions), "{notebooks}": str(ROOT / "notebooks"),
            "{video}": str(tmp_path / "run.mp4"), "{one_notebook}": str(one_notebook), "{zip}": str(tmp_path / "a.zip"),
            "{scene}": str(ROOT / "assets" / "scenes" / "assistive.toml"), "{checks}": str(ROOT / "tests" / "checks")}
    argv = [fill.get(a, a) for a in argv]
    assert main(argv) == code
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    if "--json" in argv:
        json.loads(out.out)
