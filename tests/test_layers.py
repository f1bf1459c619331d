"""Data flows one way: lower layers never import higher ones (the README's package section).

A static scan of every import statement (module level and inside functions) of every
labkit module, against the layer each package may use.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "labkit"
LEAVES = {"labkit", "labkit.errors", "labkit.progress", "labkit.resources", "labkit.paper", "labkit.registry"}
ALLOWED = {
    "ltl": set(),
    "robot": set(),
    "planning": {"ltl", "robot"},
    "control": {"robot"},
    "execution": {"ltl", "planning", "robot", "control"},
    "sim": {"ltl", "planning", "robot", "control", "execution"},
    "grading": {"ltl", "planning", "robot", "control", "execution", "sim"},
}
GUI_ONLY = ("matplotlib", "pybullet")


def imports(path):
    """(module imported, at module level?) for every import in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    top = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from ((a.name, id(node) in top) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module, id(node) in top


def modules(layer):
    return sorted((ROOT / layer).rglob("*.py"))


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports_only_what_is_below_it(layer):
    bad = []
    for path in modules(layer):
        for name, _ in imports(path):
            if not name.startswith("labkit") or name in LEAVES:
                continue
            other = name.split(".")[1]
            if other != layer and other not in ALLOWED[layer]:
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, "; ".join(bad)


def test_every_package_has_a_layer():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")} - {"benchmarks", "assets"}
    assert packages == set(ALLOWED)


def test_only_sim_imports_pybullet_and_only_drawing_code_imports_matplotlib_at_module_level():
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        for name, at_top in imports(path):
            if name.split(".")[0] == "pybullet" and not rel.startswith("sim/"):
                bad.append(f"{rel} imports pybullet")
            drawing = rel.endswith(("viz.py", "draw.py")) or rel in ("sim/camera.py",)
            if name.split(".")[0] == "matplotlib" and at_top and not drawing:
                bad.append(f"{rel} imports matplotlib at module level")
    assert not bad, "; ".join(bad)


def test_the_scan_sees_a_violation(tmp_path):
    fake = tmp_path / "m.py"
    fake.write_text("def f():\n    from labkit.sim import run_task\nimport matplotlib.pyplot\n")
    assert list(imports(fake)) == [("matplotlib.pyplot", True), ("labkit.sim", False)]
