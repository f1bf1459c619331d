"""A student's folder is copied once, regular files only, within its caps."""
import os
import socket

from labkit.grading import submission
from labkit.grading.submission import find, stage


def test_only_regular_files_and_folders_are_copied(tmp_path):
    src = tmp_path / "alice"
    (src / "sub").mkdir(parents=True)
    (src / "01.ipynb").write_text("{}")
    (src / "sub" / "data.csv").write_text("1,2")
    (src / ".ipynb_checkpoints").mkdir()
    (src / ".ipynb_checkpoints" / "01.ipynb").write_text("old")
    os.symlink(tmp_path / "elsewhere", src / "02.ipynb")
    os.symlink(tmp_path, src / "linked_folder")
    os.mkfifo(src / "03.ipynb")
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(src / "sock"))
    s.close()
    sub = stage(src, tmp_path / "work")
    assert sub.problem is None and sub.files == ("01.ipynb", "sub/data.csv") and sub.bytes == 5
    assert sub.skipped == {"02.ipynb": "a symbolic link", "03.ipynb": "a named pipe",
                           "linked_folder": "a symbolic link", "sock": "a socket"}
    assert sorted(p.name for p in (tmp_path / "work").rglob("*")) == ["01.ipynb", "data.csv", "sub"]
    assert find(sub, "01.ipynb") == (tmp_path / "work" / "01.ipynb", "")
    assert find(sub, "03.ipynb")[1] == "notebook 03.ipynb is a named pipe, which is not graded (only regular files are)"
    assert find(sub, "04.ipynb")[1] == "notebook 04.ipynb is missing from the submission"


def test_a_notebook_below_the_folder_is_found_at_the_shallowest_place(tmp_path):
    src = tmp_path / "bob"
    for rel in ("a/b/01.ipynb", "z/01.ipynb"):
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        (src / rel).write_text("{}")
    sub = stage(src, tmp_path / "work")
    assert find(sub, "01.ipynb")[0] == tmp_path / "work" / "z" / "01.ipynb"


def test_a_symlinked_folder_a_big_folder_and_a_crowded_folder_are_not_graded(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    os.symlink(real, tmp_path / "linked")
    assert stage(tmp_path / "linked", tmp_path / "w1").problem == \
        "the submission folder is a symbolic link, which is not graded (only regular files and folders are)"
    with open(real / "big.bin", "wb") as f:
        f.truncate(3 * 2**20 + 1)  # sparse: never read, its size is enough
    assert "holds more than 3 MiB of files" in stage(real, tmp_path / "w2", max_bytes=3 * 2**20).problem
    crowded = tmp_path / "crowded"
    crowded.mkdir()
    for i in range(11):
        (crowded / f"f{i}").touch()
    assert "holds more than 10 files" in stage(crowded, tmp_path / "w3", max_files=10).problem


def test_folders_nested_too_deep_are_left_out(tmp_path):
    src = tmp_path / "deep"
    path = src
    for i in range(submission.MAX_DEPTH + 2):
        path = path / f"d{i}"
    path.mkdir(parents=True)
    (path / "x.ipynb").write_text("{}")
    sub = stage(src, tmp_path / "work")
    assert sub.files == () and list(sub.skipped.values()) == [f"a folder nested deeper than {submission.MAX_DEPTH} levels"]


def test_a_student_folder_is_copied_once_for_all_its_exercises(tmp_path, course, monkeypatch):
    from labkit.grading import checks as checks_api
    from labkit.grading.grade import grade_student

    c = course.write_course(tmp_path / "course")
    folder = course.submission(tmp_path / "alice", c["instructor"])
    (folder / "data.bin").write_bytes(b"\0" * 2**20)
    copied = []
    real = submission._copy_file
    monkeypatch.setattr(submission, "_copy_file", lambda fd, name, dest, size: (copied.append(name),
                                                                                 real(fd, name, dest, size)))
    result = grade_student(folder, checks_api.load(c["checks"]))
    assert result.total == course.MAX_POINTS and len(result.exercises) == 5
    assert sorted(copied) == sorted(["data.bin", *course.NOTEBOOKS])
