"""Student release and sandboxed autograding of the course notebooks.

``release(src, dst)`` writes the student versions of instructor notebooks
(:mod:`labkit.grading.release`); ``grade(submissions, out)`` grades a folder of
submissions against the hidden checks of ``tests/checks/`` (:mod:`labkit.grading.grade`).
The hidden-check API is :mod:`labkit.grading.checks`; the confined child process is
:mod:`labkit.grading.sandbox`. Imports are lazy: the sandbox child loads only what it needs.
"""


def release(src, dst):
    """Write the student versions of the notebooks of ``src`` into ``dst`` (see
    :func:`labkit.grading.release.release`)."""
    from labkit.grading.release import release as _release

    return _release(src, dst)


def grade(submissions, out, jobs=1, progress=None, **options):
    """Grade every student folder of ``submissions`` into ``out`` (see
    :func:`labkit.grading.grade.grade`)."""
    from labkit.grading.grade import grade as _grade

    return _grade(submissions, out, jobs=jobs, progress=progress, **options)
