"""Progress bars for long work: tqdm on a terminal or in a notebook, silent otherwise."""
import sys


def bar(iterable=None, *, total=None, desc="", enabled=None):
    """Wrap ``iterable`` in a progress bar when ``enabled`` (default: stderr is a terminal).

    In Jupyter the widget bar of ``tqdm.auto`` is used. With ``enabled=False`` the
    iterable is returned unchanged, so ``--json`` output stays clean.
    """
    if enabled is None:
        enabled = sys.stderr.isatty() or "ipykernel" in sys.modules
    if not enabled:
        return iterable if iterable is not None else range(total or 0)
    from tqdm.auto import tqdm

    return tqdm(iterable, total=total, desc=desc, leave=False)


class stopwatch:
    """A context manager that prints how long its block took, for notebook cells that run
    for more than a few seconds (``⏱ Table 1 in 12.3 s``).

    >>> with stopwatch("nothing"):
    ...     pass  # doctest: +ELLIPSIS
    ⏱ nothing in 0.0 s
    """

    def __init__(self, what: str = "done"):
        self.what = what

    def __enter__(self):
        import time

        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc):
        import time

        self.seconds = time.perf_counter() - self.start
        print(f"⏱ {self.what} in {self.seconds:.1f} s")
        return False
