"""Student release and sandboxed autograding of the course notebooks.

``release(src, dst)`` writes the student versions of instructor notebooks
(:mod:`labkit.grading.release`); ``grade(submissions, out)`` grades a folder of
submissions against the hidden checks of ``tests/checks/`` (:mod:`labkit.grading.grade`).
The hidden-check API is :mod:`labkit.grading.checks`; a student's folder is copied by
:mod:`labkit.grading.submission`; the confined child process is
:mod:`labkit.grading.sandbox` (with the kernel's interfaces in :mod:`labkit.grading.linux`);
values cross between them as :mod:`labkit.grading.wire`; the grader's own work on an
answer is bounded by :mod:`labkit.grading.budget`; reports are :mod:`labkit.grading.report`.
"""
from labkit.grading.grade import grade
from labkit.grading.release import release

__all__ = ["grade", "release"]
