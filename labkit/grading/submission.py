"""A student's submission as the grader takes it: one private copy of the regular files
of their folder, made once for all their exercises, and their notebooks found in it.

Only regular files and folders are copied: a symbolic link anywhere (the student's
folder itself included), a named pipe, a socket or a device is left out, and a
notebook that is one is named in the feedback instead of graded. The folder is read
through file descriptors without following links, so nothing outside it is reached.
A folder with more than ``max_bytes`` of files or more than ``max_files`` files is
not copied (the whole submission scores 0, with the reason); folders nested deeper
than ``MAX_DEPTH`` levels are left out.

>>> import tempfile, pathlib, os
>>> src = pathlib.Path(tempfile.mkdtemp())
>>> _ = (src / "01.ipynb").write_text("{}")
>>> os.symlink("/etc/passwd", src / "02.ipynb")
>>> sub = stage(src, pathlib.Path(tempfile.mkdtemp()) / "work")
>>> sub.files, sub.skipped
(('01.ipynb',), {'02.ipynb': 'a symbolic link'})
>>> find(sub, "02.ipynb")
(None, 'notebook 02.ipynb is a symbolic link, which is not graded (only regular files are)')
"""
from __future__ import annotations

import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

MAX_DEPTH = 32
SKIPPED_FOLDERS = frozenset({".ipynb_checkpoints", "__pycache__", ".git"})
_KINDS = ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))


@dataclass(frozen=True)
class Submission:
    """The copy of one student's folder: ``work`` holds ``files`` (relative paths);
    ``skipped`` names what was left out and why; ``problem`` says why nothing is graded."""

    folder: Path
    work: Path
    files: tuple = ()
    skipped: dict = field(default_factory=dict)
    problem: str | None = None
    bytes: int = 0


def _kind(mode: int) -> str:
    return next((text for test, text in _KINDS if test(mode)), "not a regular file")


class _TooLarge(Exception):
    pass


def _copy_file(dir_fd: int, name: str, dest: str, size: int) -> None:
    fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC, dir_fd=dir_fd)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # replaced since it was listed
            return
        with open(dest, "xb") as out:
            left = size
            while left > 0:
                chunk = os.read(fd, min(left, 1 << 20))
                if not chunk:
                    break
                out.write(chunk)
                left -= len(chunk)
    finally:
        os.close(fd)


def _walk(dir_fd: int, dest: Path, rel: str, depth: int, state: dict) -> None:
    with os.scandir(dir_fd) as it:
        names = sorted(e.name for e in it)
    for name in names:
        path = f"{rel}{name}"
        try:
            st = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
        except OSError:
            continue
        if stat.S_ISDIR(st.st_mode):
            if name in SKIPPED_FOLDERS:
                continue
            if depth >= MAX_DEPTH:
                state["skipped"][path] = f"a folder nested deeper than {MAX_DEPTH} levels"
                continue
            fd = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC, dir_fd=dir_fd)
            try:
                (dest / name).mkdir()
                _walk(fd, dest / name, path + "/", depth + 1, state)
            finally:
                os.close(fd)
        elif stat.S_ISREG(st.st_mode):
            state["bytes"] += st.st_size
            state["files"].append(path)
            if state["bytes"] > state["max_bytes"] or len(state["files"]) > state["max_files"]:
                raise _TooLarge
            _copy_file(dir_fd, name, str(dest / name), st.st_size)
        else:
            state["skipped"][path] = _kind(st.st_mode)


def stage(folder: Path, work: Path, max_bytes: int = 100 * 2**20, max_files: int = 10_000) -> Submission:
    """Copy the regular files of ``folder`` into the new folder ``work`` (see the module
    docstring); the submission, with a ``problem`` if it cannot be graded."""
    folder, work = Path(folder), Path(work)
    work.mkdir(mode=0o700)
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError as exc:
        why = ("is a symbolic link, which is not graded (only regular files and folders are)"
               if os.path.islink(folder) else f"cannot be read ({exc.strerror})")
        return Submission(folder, work, problem=f"the submission folder {why}")
    state = {"bytes": 0, "files": [], "skipped": {}, "max_bytes": max_bytes, "max_files": max_files}
    try:
        _walk(fd, work, "", 0, state)
    except _TooLarge:
        limit = (f"more than {max_bytes / 2**20:g} MiB of files" if state["bytes"] > max_bytes
                 else f"more than {max_files} files")
        return Submission(folder, work, problem=f"the submission folder holds {limit} (the grader's "
                                                f"limit), so it was not graded")
    except OSError as exc:
        return Submission(folder, work, problem=f"the submission folder cannot be copied ({exc.strerror})")
    finally:
        os.close(fd)
    return Submission(folder, work, tuple(state["files"]), state["skipped"], None, state["bytes"])


def find(sub: Submission, name: str) -> tuple[Path | None, str]:
    """The copy of notebook ``name`` (in the folder, else the shallowest below it) and,
    if there is none, why."""
    found = sorted((p for p in sub.files if p.rsplit("/", 1)[-1] == name), key=lambda p: (p.count("/"), p))
    if found:
        return sub.work / found[0], ""
    bad = sorted(p for p in sub.skipped if p.rsplit("/", 1)[-1] == name)
    if bad:
        return None, (f"notebook {name} is {sub.skipped[bad[0]]}, which is not graded "
                      f"(only regular files are)")
    return None, f"notebook {name} is missing from the submission"
