"""Student release of notebooks: stubs, removed hidden tests, cleared outputs, all else
byte for byte; deterministic, idempotent; clean errors; the result runs up to the first
exercise."""
import json
import re

import nbformat
import pytest
from labkit.book import notebook_client
from nbclient.exceptions import CellExecutionError
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_output

from labkit.cli import main
from labkit.errors import GradingError
from labkit.grading import release
from labkit.grading.release import read_notebook, release_notebook


@pytest.fixture
def inst(tmp_path, course):
    return course.write_course(tmp_path)["instructor"]


def cells(path):
    return json.loads(path.read_text())["cells"]


def test_release_replaces_solutions_and_removes_hidden_tests(inst, tmp_path, course):
    out = tmp_path / "student"
    written = release(inst, out)
    assert written == [out / name for name in course.NOTEBOOKS]
    src, rel = cells(inst / "01_fixture.ipynb"), cells(out / "01_fixture.ipynb")
    assert len(rel) == len(src) - 1  # the hidden-tests cell is gone
    text = "".join("".join(c["source"]) for c in rel)
    assert "BEGIN" not in text and "END SOLUTION" not in text and "x * x" not in text
    square = next(c for c in rel if c["metadata"].get("labkit", {}).get("exercise") == "01-square")
    assert "".join(square["source"]) == ('def square(x):\n    """x squared (int or float in, same type out)."""\n'
                                         '    # YOUR CODE HERE\n    raise NotImplementedError()\n')
    answer = next(c for c in rel if c["metadata"].get("labkit", {}).get("exercise") == "01-answer")
    assert "".join(answer["source"]).endswith("# YOUR CODE HERE\nANSWER = None\n")
    unchanged = [c for c in src if "BEGIN" not in "".join(c["source"])]
    assert unchanged == [c for c in rel if c in unchanged] and len(unchanged) == len(rel) - 3


def test_release_is_deterministic_and_idempotent(inst, tmp_path, course):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    release(inst, a)
    release(inst, b)
    release(a, c)
    for name in course.NOTEBOOKS:
        assert (a / name).read_bytes() == (b / name).read_bytes() == (c / name).read_bytes()


def test_outputs_cleared_and_other_cells_byte_for_byte(tmp_path):
    plain = new_notebook(cells=[new_markdown_cell("# Title ✓"), new_code_cell("print(1)")])
    nbformat.write(plain, tmp_path / "plain.ipynb")
    release(tmp_path / "plain.ipynb", tmp_path / "out")
    assert (tmp_path / "out" / "plain.ipynb").read_bytes() == (tmp_path / "plain.ipynb").read_bytes()
    plain.cells[1].outputs = [new_output("stream", name="stdout", text="1\n")]
    plain.cells[1].execution_count = 7
    nbformat.write(plain, tmp_path / "ran.ipynb")
    release(tmp_path / "ran.ipynb", tmp_path / "out")
    assert (tmp_path / "out" / "ran.ipynb").read_bytes() == (tmp_path / "plain.ipynb").read_bytes()


def test_malformed_markers_and_unmarked_exercises_are_errors(tmp_path):
    nb = new_notebook(cells=[new_markdown_cell("hi"), new_code_cell("def f():\n    ### BEGIN SOLUTION\n    return 1\n")])
    with pytest.raises(GradingError, match=r"bad\.ipynb: cell 1: line 2: the solution block is never closed"):
        release_notebook(nb, "bad.ipynb")
    nb = new_notebook(cells=[new_code_cell("def f():\n    return 1\n", metadata={"labkit": {"exercise": "09-f"}})])
    with pytest.raises(GradingError, match=r"leak\.ipynb: cell 0 \(exercise 09-f\): an exercise cell without"):
        release_notebook(nb, "leak.ipynb")


def test_release_refuses_to_overwrite_the_sources(inst, tmp_path):
    with pytest.raises(GradingError, match="overwrite the instructor notebooks"):
        release(inst, inst)
    (tmp_path / "empty").mkdir()
    with pytest.raises(GradingError, match="no .ipynb"):
        release(tmp_path / "empty", tmp_path / "x")


def test_cli_release_and_its_clean_error(inst, tmp_path, capsys):
    assert main(["release", str(inst), "--out", str(tmp_path / "s")]) == 0
    assert "wrote" in capsys.readouterr().out
    (inst / "03_bad.ipynb").write_text(json.dumps(new_notebook(cells=[new_code_cell("### END SOLUTION")])))
    assert main(["release", str(inst), "--out", str(tmp_path / "t")]) == 2
    assert "labkit: error: 03_bad.ipynb: cell 0: line 1: '### END SOLUTION' without a matching BEGIN" \
        in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def test_released_notebook_runs_up_to_the_first_exercise(inst, tmp_path):
    release(inst, tmp_path / "s")
    nb = nbformat.read(tmp_path / "s" / "01_fixture.ipynb", as_version=4)
    client = notebook_client(nb, timeout=60, kernel_name="python3", allow_errors=False)
    with pytest.raises(CellExecutionError) as err:
        client.execute()
    assert "NotImplementedError" in str(err.value)
    first_exercise = next(i for i, c in enumerate(nb.cells) if "exercise" in c.metadata.get("labkit", {}))
    ran = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and c.get("execution_count")]
    failed = max(ran)
    assert nb.cells[failed].metadata["labkit"] == {"check": "01-square"} and failed == first_exercise + 1
    assert "setup ok" in nb.cells[1].outputs[0]["text"]


@pytest.mark.parametrize("nb,words", [
    ({"cells": [1]}, "cell 0 is an int, not an object"),
    ({"cells": [{"cell_type": "code", "source": "x", "metadata": []}]}, "cell 0: its metadata is a list"),
    ({"cells": [{"cell_type": "code", "source": 5}]}, "cell 0: its source is an int, not text"),
    ({"cells": [{"cell_type": "code", "source": ["a", 3]}]}, "cell 0: its source is a list, not text"),
    ({"cells": [{"cell_type": "python", "source": ""}]}, "cell 0: its cell_type is not one of code"),
    ({"cells": [{"cell_type": "code", "source": "", "metadata": {"labkit": {"exercise": 5}}}]},
     "labkit metadata 'exercise' has the wrong type"),
    ({"cells": [{"cell_type": "code", "source": "", "metadata": {"labkit": []}}]}, "its labkit metadata is a list"),
    ({"cells": [{"cell_type": "code", "source": "", "outputs": {}}]}, "its outputs are not a list"),
    ({"cells": [], "metadata": [1]}, "its metadata is a list"),
    ({"cells": [{"cell_type": "code", "source": "", "metadata": {"x": [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[
        [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]}}]},
     "nested deeper than 64 levels"),
])
def test_malformed_notebooks_are_refused_naming_the_cell_and_field(tmp_path, nb, words):
    path = tmp_path / "bad.ipynb"
    path.write_text(json.dumps(nb))
    with pytest.raises(GradingError, match=re.escape(words)):
        read_notebook(path)


def test_json_nested_beyond_the_parser_is_refused_cleanly(tmp_path):
    path = tmp_path / "deep.ipynb"
    path.write_text('{"cells": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(GradingError, match="nested too deeply"):
        read_notebook(path)
