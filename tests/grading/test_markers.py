"""Solution and hidden-test markers: what the student version of a cell is, and the
errors of malformed markers (naming notebook, cell and line)."""
import pytest

from labkit.errors import GradingError
from labkit.grading.markers import blocks, student_source


def test_solution_inside_a_function_becomes_raise_not_implemented():
    src = ('def f(x, y):\n    """Sum."""\n    z = x\n    ### BEGIN SOLUTION\n    return z + y\n'
           '    ### END SOLUTION\n\n\nprint("after")\n')
    assert student_source(src) == ('def f(x, y):\n    """Sum."""\n    z = x\n    # YOUR CODE HERE\n'
                                   '    raise NotImplementedError()\n\n\nprint("after")\n')


def test_solution_as_the_whole_body_and_in_a_nested_function():
    src = ("class A:\n    def m(self):\n        ### BEGIN SOLUTION\n        return 1\n        ### END SOLUTION\n")
    assert student_source(src) == ("class A:\n    def m(self):\n        # YOUR CODE HERE\n"
                                   "        raise NotImplementedError()\n")


def test_top_level_solution_becomes_empty_assignments():
    src = "import math\n### BEGIN SOLUTION\nA = 1\nB, C = 2, [3]\nA += 1\n### END SOLUTION\nprint(A)"
    assert student_source(src) == "import math\n# YOUR CODE HERE\nA = None\nB = None\nC = None\nprint(A)"


def test_top_level_solution_without_assignments_raises():
    src = "### BEGIN SOLUTION\nprint('hi')\n### END SOLUTION\n"
    assert student_source(src) == "# YOUR CODE HERE\nraise NotImplementedError()\n"


def test_two_blocks_and_hidden_tests_removed():
    src = ("def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n"
           "### BEGIN HIDDEN TESTS\nassert f() == 1\n### END HIDDEN TESTS\n"
           "def g():\n    ### BEGIN SOLUTION\n    return 2\n    ### END SOLUTION")
    assert student_source(src) == ("def f():\n    # YOUR CODE HERE\n    raise NotImplementedError()\n"
                                   "def g():\n    # YOUR CODE HERE\n    raise NotImplementedError()")


def test_markdown_solution_becomes_your_answer_here():
    src = "Why?\n\n### BEGIN SOLUTION\nBecause.\n### END SOLUTION\n"
    assert student_source(src, markdown=True) == "Why?\n\nYOUR ANSWER HERE\n"


def test_unmarked_source_is_unchanged_byte_for_byte():
    src = "x = 1  \r\n\tdef weird(): pass\n# ### BEGIN SOLUTION is only a marker alone on its line\n"
    assert student_source(src) == src


@pytest.mark.parametrize("src,msg", [
    ("### BEGIN SOLUTION\nx = 1\n", "nb.ipynb: cell 4: line 1: the solution block is never closed"),
    ("x = 1\n### END SOLUTION\n", "nb.ipynb: cell 4: line 2: '### END SOLUTION' without a matching BEGIN"),
    ("### BEGIN SOLUTION\n### BEGIN SOLUTION\nx = 1\n### END SOLUTION\n### END SOLUTION\n",
     "nb.ipynb: cell 4: line 2: '### BEGIN SOLUTION' inside the solution block opened at line 1"),
    ("### BEGIN HIDDEN TESTS\n### BEGIN SOLUTION\n", "line 2: '### BEGIN SOLUTION' inside the hidden block"),
    ("### BEGIN SOLUTION\nx = 1\n### END HIDDEN TESTS\n", "line 3: '### END HIDDEN TESTS' closes the solution block"),
    ("### BEGIN HIDDEN TESTS\nassert 1\n", "line 1: the hidden block is never closed"),
])
def test_malformed_markers_name_notebook_cell_and_line(src, msg):
    with pytest.raises(GradingError) as err:
        blocks(src, where="nb.ipynb: cell 4")
    assert msg in str(err.value)
