"""The hidden-check API: comparers that never reveal the expected value, the reference
scan, and how check modules are prepared."""
import numpy as np
import pytest

from labkit.errors import GradingError
from labkit.grading import checks
from labkit.grading.checks import case, close, equal, exercise, same_formula, same_language, unordered


def test_equal_is_strict_about_values_and_bools_but_not_list_vs_tuple():
    assert equal([1, (2, {"a": {3}})], ((1), [2, {"a": {3}}])) is None
    assert equal(1, True) == "returned 1, which is not a bool"
    assert equal({"a": 1, "b": 2}, {"a": 1, "c": 2}).startswith("returned a dict with wrong keys (1 missing")
    assert equal([1, 2, 4], [1, 2, 3]) == "returned 4 at [2], which is wrong"
    wrong = np.eye(2)
    wrong[0, 1] = 0.5
    assert equal(np.eye(2), np.eye(2)) is None and equal(wrong, np.eye(2)).endswith("1 of 4 entries are wrong")


def test_messages_describe_the_students_value_never_the_expected_one():
    secret = 123456.789
    for got in (1.0, [1.0], "x", None, {"k": 1.0}):
        msg = close(1e-6)(got, secret) if not isinstance(got, dict) else equal(got, {"k": secret})
        assert msg and "123456" not in msg


def test_close_and_shapes():
    assert close(1e-9)(np.array([1.0, 2.0]) + 1e-12, [1.0, 2.0]) is None
    assert close(1e-9)(np.zeros(3), np.zeros(4)) == "returned shape (3,), expected shape (4,)"
    assert close(1e-9)("abc", 1.0) == "returned 'abc', which is not numeric"


def test_unordered():
    assert unordered([(1, 2), (0, 1)], [(0, 1), (1, 2)]) is None
    assert unordered([(1, 2), (1, 2)], [(0, 1), (1, 2)]) is not None


def test_formula_and_language_comparers():
    from labkit.ltl import parse, to_dfa

    phi1 = parse("E(pmh & psp & X E pmp)")
    assert same_formula()("F(pmh & psp & X F pmp)", phi1) is None
    assert "which does not parse" in same_formula()("F(pmh &", phi1)
    assert "disagrees with the specification on the word" in same_formula()("F pmp", phi1)
    assert same_language()(to_dfa(parse("F(psp & pmh & X F pmp)")), to_dfa(phi1)) is None
    msg = same_language()(to_dfa(parse("F(pmh & psp & F pmp)")), to_dfa(phi1))
    assert msg == "returned an automaton that accepts the word [{pmh, pmp, psp}], which is wrong"
    assert same_language()([1, 2], to_dfa(phi1)) == "returned [1, 2], which is not an automaton"


@pytest.mark.parametrize("source,hit", [
    ("from labkit.robot.dh import dh_transform", True),
    ("from labkit.robot import dh\ndh.dh_transform(0, 0, 0, 0)", True),
    ("import labkit.robot.dh as k\nk.dh_transform", True),
    ("import labkit\nlabkit.robot.dh.dh_transform", True),
    ("from labkit.robot.dh import SerialArm\ndef dh_transform(a, d, al, th):\n    return SerialArm", False),
    ("import numpy as np\nnp.dh_transform", False),
])
def test_reference_scan(source, hit):
    assert bool(checks.reference_uses(source, ["labkit.robot.dh:dh_transform"])) is hit


def test_prepare_computes_expected_values_with_the_reference_once():
    @exercise("99-dh", points=2, reference={"dh": "labkit.robot.dh:dh_transform"})
    def ex(rng):
        yield case("zero", "dh", 0.0, 0.0, 0.0, 0.0)
        yield case("random", "dh", *rng.uniform(size=4))

    prep = checks.prepare(ex)
    assert np.allclose(prep.expected[0], np.eye(4)) and len(prep.calls) == 2
    assert prep.exercise.tripwires == ("labkit.robot.dh:dh_transform",)
    again = checks.prepare(ex)  # seeded from the exercise id: the same random case
    assert np.array_equal(again.expected[1], prep.expected[1])


def test_prepare_errors_name_the_exercise_and_case():
    @exercise("99-bad", points=1, reference="labkit.robot.dh:dh_transform")
    def bad(rng):
        yield case("too few arguments", "f", 1.0)

    with pytest.raises(GradingError, match=r"exercise 99-bad: case 'too few arguments': the reference labkit.robot.dh:dh_transform raised TypeError"):
        checks.prepare(bad)

    @exercise("99-empty", points=1)
    def empty(rng):
        return iter(())

    with pytest.raises(GradingError, match="exercise 99-empty has no cases"):
        checks.prepare(empty)


def test_feedback_text_of_sets_does_not_depend_on_hashing():
    assert checks.describe({"b", "a", ("c",)}) == "{'a', 'b', ('c',)}"
    assert checks.describe([frozenset({3, 1}), set()]) == "[frozenset({1, 3}), set()]"


def test_one_loader_declares_every_check_module_and_refuses_duplicate_ids(tmp_path, course):
    c = course.write_course(tmp_path)
    modules = checks.declared(c["checks"])
    assert [(m.path.name, m.notebook, [e.id for e in m.exercises]) for m in modules] == [
        ("nb01.py", "01_fixture.ipynb", ["01-square", "01-dh", "01-answer"]),
        ("nb02.py", "02_fixture.ipynb", ["02-sort"]), ("nb03.py", "03_fixture.ipynb", ["03-spec"])]
    assert [p.exercise.id for nc in checks.load(c["checks"]) for p in nc.exercises] == \
        ["01-square", "01-dh", "01-answer", "02-sort", "03-spec"]
    (c["checks"] / "nb04.py").write_text((c["checks"] / "nb02.py").read_text())
    with pytest.raises(GradingError, match="exercise 02-sort already declared in nb02.py"):
        checks.declared(c["checks"])


def test_the_cell_scans_survive_any_source():
    for source in ("(" * 100_000, "x = " + "-" * 200_000 + "1", "a\0b", "x = " + "+".join(["1"] * 200_000)):
        assert checks.parse_cell(source) is None
        assert checks.reference_uses(source, ["labkit.robot.dh:dh_transform"]) == []
        assert checks.labkit_imports(source) == []
    assert checks.labkit_imports("from labkit import ltl\nimport labkit.robot.dh\nfrom . import x") == \
        ["labkit", "labkit.ltl", "labkit.robot.dh"]


def test_link_plane_motions_accepts_the_two_end_rows_and_tells_a_one_end_design_apart():
    """The comparer samples the link; the two ends' rows (eq. 3, affine along the link) must
    match it exactly at random states, and the far end's rows alone must not where the near
    end is the lower one, close to the plane and able (within the velocity limits) to approach
    it faster than eq. (3) permits."""
    import numpy as np

    from labkit.grading.checks import link_plane_motions
    from labkit.robot import planar

    arm, rng = planar(), np.random.default_rng(16)

    def rows(q, link, normal, offset, d_safe, eta, ends):
        frames, n = arm.frames(q), np.asarray(normal)
        points = [frames[e][:3, 3] for e in ends]
        return (np.array([-n @ arm.jacobian(q, point=p, link=link)[:3] for p in points]),
                np.array([eta * (n @ p - offset - d_safe) for p in points]))

    told_apart = 0
    for _ in range(20):
        q, link = arm.random_q(rng), int(rng.integers(2, 4))   # links 2, 3: both ends move
        near, far = (arm.frames(q)[e][2, 3] for e in (link - 1, link))
        offset = min(near, far) - 0.02 - float(rng.uniform(0.0, 0.03))   # just below the link's lower end
        problem = (q, link, (0.0, 0.0, 1.0), offset, 0.02, 2.0)
        assert link_plane_motions(rows(*problem, ends=(link - 1, link)), problem) is None
        (W_near,), (w_near,) = rows(*problem, ends=(link - 1,))
        if near < far and np.abs(W_near) @ arm.qd_max > w_near + 0.05:   # the near end can approach too fast
            assert link_plane_motions(rows(*problem, ends=(link,)), problem) == \
                "allows a velocity that the constraint forbids"
            told_apart += 1
    assert told_apart >= 5
