"""The scene file and its loader: the paper's scene, and every bad scene refused by field."""
import json
import math
import os
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit.errors import SceneError
from labkit.planning.scene import DEFAULT_SCENE, INTER, load_scene, parse_scene

TEXT = DEFAULT_SCENE.read_text()


def test_paper_scene_contents():
    s = load_scene()
    assert s.object_names == ("meat", "salad", "book", "pen")
    assert len(s.locations) == 8
    assert [loc.label for loc in s.locations].count("pers") == 2
    assert s.labels == ("book", "cool", "heat", "pen", "pers", "prep", "wait")
    assert dict(s.initial) == {"meat": "prep", "salad": "wait", "book": "pers-1", "pen": "pen"}
    assert set(s.tasks) == {"task1", "task2", "task2_tightened"}
    assert len(s.walls) == 2 and s.table.top == pytest.approx(0.75)
    for loc in s.locations:  # every region on the table top, inside the reach
        assert loc.centre[2] == pytest.approx(s.table.top)
        assert math.dist(loc.centre, s.robot.shoulder) < s.robot.reach
    for obj in s.objects:
        assert min(obj.size[:2]) <= s.robot.gripper_opening
    assert s.position(INTER) == s.inter and s.label_of(INTER) is None


def test_loads_from_any_cwd(tmp_path):
    old = os.getcwd()
    try:
        os.chdir(tmp_path)
        assert load_scene().name == "assistive"
    finally:
        os.chdir(old)


def test_scene_is_immutable():
    s = load_scene()
    with pytest.raises(Exception):
        s.name = "x"
    with pytest.raises(TypeError):
        s.initial["meat"] = "heat"


def test_exclusive_groups_cover_each_object():
    s = load_scene()
    groups = s.exclusive_groups()
    assert len(groups) == 4
    assert groups[0] == frozenset(f"meat@{lab}" for lab in s.labels)
    assert frozenset().union(*groups) == frozenset(s.propositions())


def test_resolve_task_and_suggestions():
    s = load_scene()
    f = s.resolve_task("task1")
    assert f.aps == {"meat@heat", "salad@pers", "meat@pers"}
    assert s.resolve_task("E meat@cool").aps == {"meat@cool"}
    with pytest.raises(SceneError, match="did you mean 'salad'"):
        s.resolve_task("E salat@pers")
    with pytest.raises(SceneError, match="did you mean 'pers'"):
        s.resolve_task("E meat@person")
    with pytest.raises(SceneError, match="task1"):
        s.resolve_task("task3")


def test_with_arrangement_checks():
    s = load_scene()
    t = s.with_arrangement({"meat": "heat", "salad": "wait", "book": "book", "pen": "pen"})
    assert t.arrangement0 == ("heat", "wait", "book", "pen") and s.arrangement0[0] == "prep"
    with pytest.raises(SceneError, match="one object per location"):
        s.with_arrangement({"meat": "wait", "salad": "wait", "book": "book", "pen": "pen"})


BAD = [
    # (replace this, by this, the error names this field)
    ('at = "wait"', 'at = "prep"', r"objects\.salad.*one object per location"),
    ('at = "wait"\n', "\n", r"objects\.salad\.at.*no location"),
    ('at = "wait"', 'at = "waiting"', r"unknown location 'waiting'.*did you mean 'wait'"),
    ("salad@pers & X E meat@pers", "salad@perss & X E meat@pers", r"tasks\.task1.*'perss'.*'pers'"),
    ("salad@pers & X E meat@pers", "salat@pers & X E meat@pers", r"tasks\.task1.*'salat'"),
    ("centre = [-0.48, 0.12]", "centre = [-0.78, -0.45]", r"locations\.prep\.centre.*(not on the table|reach)"),
    ("reach = 0.91", "reach = 0.5", r"out of reach"),
    ("centre = [-0.46, -0.16]", "centre = [-0.46, 0.06]", r"locations\.heat\.centre.*overlaps 'prep'"),
    ('name = "heat"', 'name = "prep"', r"locations\[1\]\.name.*duplicate"),
    ('name = "heat"', 'name = "inter"', r"reserved"),
    ("size = [0.06, 0.06, 0.05]", "size = [0.10, 0.10, 0.05]", r"objects\.meat\.size.*gripper"),
    ("size = [0.06, 0.06, 0.05]", "size = [0.06, 0.06]", r"objects\.meat\.size.*3 numbers"),
    ("mass = 0.15", 'mass = "heavy"', r"objects\.meat\.mass.*expected"),
    ("mass = 0.15", "mass = -1.0", r"objects\.meat\.mass.*positive"),
    ('label = "cool"', "label = 3", r"locations\.cool\.label.*expected str"),
    ("\n[robot]\n", "\n[robott]\n", r"scene\.robot.*missing"),
    ("shoulder_height = 0.2755\n", "\n", r"robot\.shoulder_height.*missing"),
    ("rgba = [0.9, 0.15, 0.15, 0.5]", "rgba = [2.0, 0.15, 0.15, 0.5]", r"locations\.heat\.rgba"),
    ("position = [0.0, -0.02, 1.05]", "position = [0.0, -0.02, 2.5]", r"inter\.position.*reach"),
    ('task1 = "', 'task1 = 3 #"', r"tasks\.task1.*formula string"),
    ("\n[table]\n", "\n[table\n", r"malformed TOML"),
    ("X E meat@pers)", "X E meat@pers", r"tasks\.task1.*position"),
    ("task1 = \"E(", "task1 = \"G(", r"tasks\.task1.*co-safe"),
]


@pytest.mark.parametrize("old, new, message", BAD)
def test_bad_scene_names_the_field(old, new, message):
    assert old in TEXT
    with pytest.raises(SceneError, match=message):
        parse_scene(TEXT.replace(old, new, 1))


def test_missing_file():
    with pytest.raises(SceneError, match="cannot read"):
        load_scene("/nonexistent/scene.toml")


def test_the_scene_tasks_are_the_papers_formulas():
    from labkit.ltl import parse
    from labkit.paper import PHI1, PHI2, PHI2_TIGHTENED

    s = load_scene()
    for name, text in (("task1", PHI1), ("task2", PHI2), ("task2_tightened", PHI2_TIGHTENED)):
        assert s.resolve_task(name) == parse(text), name


# ------------------------------------------------------------------ object names and formulas
# The rule: a scene accepts an object name made of letters, digits, _ and - (not starting
# with a digit or -), and every such name can be written in a formula: bare (cup-1@heat),
# or quoted when it starts like a run of prefix operators ("Fork@heat", as Spot quotes "Fa").
NAMES = st.from_regex(r"[A-Za-z_][A-Za-z0-9_\-]{0,8}", fullmatch=True).filter(
    lambda n: n not in ("salad", "book", "pen"))


def with_object(name: str, task: str) -> str:
    """The paper's scene with meat renamed ``name`` and one task, written as a TOML literal."""
    return TEXT.split("\n[tasks]")[0].replace('name = "meat"', f'name = "{name}"', 1) + f"\n[tasks]\ngo = '{task}'\n"


@settings(max_examples=150, deadline=None)
@given(NAMES)
def test_every_object_name_the_loader_accepts_a_formula_can_name(name):
    from labkit.ltl import Finally, Prop, parse

    goal = Finally(Prop(f"{name}@heat"))
    printed = str(goal)
    scene = parse_scene(with_object(name, printed))
    assert scene.object_names[0] == name and scene.resolve_task("go") == goal == parse(printed)
    needs_quotes = re.match(r"[FGXE]+[a-z_]", name) is not None     # Fork@heat is F ork@heat
    assert ('"' in printed) == needs_quotes, printed
    if not needs_quotes:
        assert parse(f"E({name}@heat & X E {name}@pers)").aps == {f"{name}@heat", f"{name}@pers"}


@pytest.mark.parametrize("name", ["1cup", "-cup", "cup 1", "cup@x", "cup.1", "cüp", "", "cup\"1"])
def test_object_names_no_formula_can_write_are_refused_at_load(name):
    with pytest.raises(SceneError, match=r"objects\[0\]\.name"):
        parse_scene(with_object(name, "F salad@heat").replace(f'name = "{name}"', f"name = {json.dumps(name)}", 1))


def test_a_dashed_object_is_planned_for():
    from labkit.planning import plan_task

    scene = parse_scene(with_object("cup-1", "E(cup-1@heat & X E cup-1@pers)"))
    r = plan_task(scene, "go")
    assert r.found and r.plan.moved()[-1][0] == "cup-1" and "cup-1@heat" in r.dfa.ap
