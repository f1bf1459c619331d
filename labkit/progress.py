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
