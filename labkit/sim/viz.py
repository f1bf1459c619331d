"""Course figures of this stage, registered for `labkit render` (see labkit.figures)."""
FIGURES = {}
